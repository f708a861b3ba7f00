//! Block culling by bounds and normal cone, before any triangle of the block
//! is touched (the streaming renderer's only per-block work).
//!
//! - View: the block's lattice box is outside the view when all eight
//!   corners lie on the outer side of one of the five planes through the eye
//!   (left, right, top, bottom edges of the ray grid widened by one sample,
//!   and the near plane). Exact for planes; conservative for the box.
//! - Facing away (only with back-face culling): every normal `n` in the cone
//!   (unit axis `a`, half angle `theta < 90 deg`) and every point `p` of the
//!   box's bounding sphere (centre `c`, radius `rho`) satisfy `n.(p - h) > 0`
//!   when `(a.v) cos(theta) - |a x v| sin(theta) > rho`, `v = c - h` (the
//!   smallest `n.v` over the cone is `|v| cos(angle(a, v) + theta)`).

use glam::DVec3;

use crate::transform::{LatticeBox, LatticeView};

/// A cone holding every triangle normal of a block.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalCone {
    /// Unit axis.
    pub axis: [f32; 3],
    /// Cosine of the half angle (`<= 0` means the cone holds no useful
    /// bound: the block faces every way).
    pub cos_half_angle: f32,
}

/// What a decoder knows about a block before decoding its triangles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockBounds {
    /// Lattice box of the block's vertices.
    pub bbox: LatticeBox,
    /// Normal cone of the block's triangles, if known.
    pub cone: Option<NormalCone>,
}

/// Why a block was skipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Culled {
    /// Entirely outside the view (or before the near plane).
    View,
    /// Every triangle faces away from the eye.
    Facing,
}

fn p(q: [i32; 3]) -> DVec3 {
    DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64)
}

/// Tests a block against the view; `cull_back` enables the cone test.
pub fn cull_block(view: &LatticeView, b: &BlockBounds, cull_back: bool) -> Option<Culled> {
    let g = &view.grid;
    let f = g.focal_samples;
    let hw = 0.5 * g.width as f64 + 1.0;
    let hh = 0.5 * g.height as f64 + 1.0;
    let near = view.e_near as f64 / 2f64.powi(view.k_bits as i32);
    let rel: Vec<(f64, f64, f64)> = b
        .bbox
        .corners()
        .iter()
        .map(|&c| {
            let d = p(c) - view.eye_lsb;
            (d.dot(g.right) * f, d.dot(g.down) * f, d.dot(g.forward))
        })
        .collect();
    let outside = |test: &dyn Fn(&(f64, f64, f64)) -> bool| rel.iter().all(test);
    if outside(&|r| r.2 <= near)
        || outside(&|r| r.0 < -hw * r.2)
        || outside(&|r| r.0 > hw * r.2)
        || outside(&|r| r.1 < -hh * r.2)
        || outside(&|r| r.1 > hh * r.2)
    {
        return Some(Culled::View);
    }
    if cull_back {
        if let Some(cone) = b.cone {
            if cone.cos_half_angle > 0.0 {
                let a = DVec3::new(
                    cone.axis[0] as f64,
                    cone.axis[1] as f64,
                    cone.axis[2] as f64,
                )
                .normalize_or_zero();
                let cos_t = cone.cos_half_angle as f64;
                let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
                let c = (p(b.bbox.min) + p(b.bbox.max)) * 0.5;
                let rho = (p(b.bbox.max) - p(b.bbox.min)).length() * 0.5 + 1.0;
                let v = c - view.eye_lsb;
                if a.dot(v) * cos_t - a.cross(v).length() * sin_t > rho {
                    return Some(Culled::Facing);
                }
            }
        }
    }
    None
}
