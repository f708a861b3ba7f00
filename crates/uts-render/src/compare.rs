//! Accuracy of a frame against the reference frame at the same camera
//! (the measure paired with every rendering method).
//!
//! Per sample, both frames on the same ray grid:
//! - hole: the reference has a hit, the method none; an *interior* hole also
//!   has all 8 neighbours covered in the reference (inside the silhouette);
//! - spill: the method has a hit, the reference none;
//! - both covered: depth error `|t - t_ref| / t_ref`; normal angle error;
//!   "within bound (11)": the hit point lies within `0.5 alpha t_ref` of the
//!   true hit, `alpha = 1 / f` the sample angle at the image centre (both
//!   points lie on the same ray, so this is `|t - t_ref| <= 0.5 alpha t_ref`:
//!   the article's `angle(P, K) <= 0.5 alpha` read as the position error,
//!   seen across the ray, of half a sample); "farther": `t - t_ref` above
//!   three sample sizes, `3 t_ref / f` (a farther surface showing through the
//!   nearer one).
//!
//! Shares are of the samples the reference covers.

use serde::Serialize;

use crate::camera::RayGrid;
use crate::frame::Frame;

/// Accuracy figures of one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Accuracy {
    /// Samples the reference covers.
    pub reference_covered: u64,
    /// Samples the method covers.
    pub method_covered: u64,
    /// Holes (reference hit, method none).
    pub holes: u64,
    /// Holes with all 8 neighbours covered in the reference.
    pub interior_holes: u64,
    /// Spills (method hit, reference none).
    pub spills: u64,
    /// `holes / reference_covered`.
    pub hole_share: f64,
    /// `interior_holes / reference_covered`.
    pub interior_hole_share: f64,
    /// `spills / reference_covered`.
    pub spill_share: f64,
    /// Median of `|t - t_ref| / t_ref` over samples both cover.
    pub depth_rel_median: f64,
    /// 95th percentile of the same.
    pub depth_rel_p95: f64,
    /// Largest of the same.
    pub depth_rel_max: f64,
    /// Median normal angle error, degrees.
    pub normal_deg_median: f64,
    /// 95th percentile normal angle error, degrees.
    pub normal_deg_p95: f64,
    /// Share of both-covered samples within bound (11), `0.5 alpha`.
    pub within_half_alpha_share: f64,
    /// Share of reference-covered samples showing a surface more than three
    /// sample sizes farther than the reference's.
    pub farther_share: f64,
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let k = ((v.len() - 1) as f64 * q).round() as usize;
    let (_, x, _) = v.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    *x
}

/// Compares `method` with `reference` (same grid).
///
/// # Panics
/// If the frames differ in size.
pub fn compare(method: &Frame, reference: &Frame, grid: &RayGrid) -> Accuracy {
    assert_eq!(
        (method.width, method.height),
        (reference.width, reference.height),
        "frames differ in size"
    );
    let (w, h) = (reference.width as i64, reference.height as i64);
    let covered = |i: i64, j: i64| {
        i >= 0 && j >= 0 && i < w && j < h && reference.hits[(j * w + i) as usize].is_some()
    };
    let mut a = Accuracy::default();
    let mut depth = Vec::new();
    let mut angle = Vec::new();
    let (mut within, mut farther) = (0u64, 0u64);
    let f = grid.focal_samples;
    for j in 0..h {
        for i in 0..w {
            let k = (j * w + i) as usize;
            match (method.hits[k], reference.hits[k]) {
                (Some(_), None) => a.spills += 1,
                (None, Some(_)) => {
                    a.holes += 1;
                    let interior = (-1..=1).all(|dj| (-1..=1).all(|di| covered(i + di, j + dj)));
                    if interior {
                        a.interior_holes += 1;
                    }
                }
                (Some(m), Some(r)) => {
                    let err = (m.t_m - r.t_m).abs();
                    depth.push(err / r.t_m);
                    angle.push(
                        m.normal
                            .as_dvec3()
                            .dot(r.normal.as_dvec3())
                            .clamp(-1.0, 1.0)
                            .acos()
                            .to_degrees(),
                    );
                    if err <= 0.5 * r.t_m / f {
                        within += 1;
                    }
                    if m.t_m - r.t_m > 3.0 * r.t_m / f {
                        farther += 1;
                    }
                }
                (None, None) => {}
            }
        }
    }
    a.reference_covered = reference.covered() as u64;
    a.method_covered = method.covered() as u64;
    let rc = a.reference_covered.max(1) as f64;
    a.hole_share = a.holes as f64 / rc;
    a.interior_hole_share = a.interior_holes as f64 / rc;
    a.spill_share = a.spills as f64 / rc;
    a.within_half_alpha_share = within as f64 / depth.len().max(1) as f64;
    a.farther_share = farther as f64 / rc;
    a.depth_rel_max = depth.iter().copied().fold(0.0, f64::max);
    a.depth_rel_median = quantile(&mut depth, 0.5);
    a.depth_rel_p95 = quantile(&mut depth, 0.95);
    a.normal_deg_median = quantile(&mut angle, 0.5);
    a.normal_deg_p95 = quantile(&mut angle, 0.95);
    a
}
