//! The object's size inputs of (15), (16) and (19): its largest linear size
//! `l_TS` ("in any direction"), its axis extents and its surface area.
//!
//! `l_TS` is the diameter of the vertex set. The exact diameter costs
//! `O(n^2)` (or a convex hull); this module computes a lower bound that is
//! exact for most shapes: the widths of the set along 13 symmetric and 128
//! Fibonacci directions are taken in one pass, and the largest distance
//! between the extreme points found is the estimate. The width along any
//! direction is at most the diameter, and the extreme points of the
//! direction nearest the diameter's are within `1 - cos(theta)` of it
//! (`theta` about 0.15 rad for this set, so within about 1 %). The axis-aligned
//! box diagonal, an upper bound, is reported beside it.

use serde::Serialize;

/// Number of Fibonacci directions on the hemisphere used by [`ObjectSize::from_points`].
const FIBONACCI_DIRECTIONS: usize = 128;

/// Size and area of an object, metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ObjectSize {
    /// Largest linear size `l_TS`, metres (a lower bound of the diameter,
    /// see the module docs; exact when given by hand).
    pub l_ts_m: f64,
    /// Axis-aligned extents `[x, y, z]`, metres, when known.
    pub extent_m: Option<[f64; 3]>,
    /// Axis-aligned box diagonal, metres: an upper bound of the diameter.
    pub aabb_diagonal_m: Option<f64>,
    /// Surface area `S`, square metres.
    pub area_m2: f64,
}

impl ObjectSize {
    /// An object given by its size and area alone (as in Table 2).
    pub fn new(l_ts_m: f64, area_m2: f64) -> ObjectSize {
        ObjectSize {
            l_ts_m,
            extent_m: None,
            aabb_diagonal_m: None,
            area_m2,
        }
    }

    /// Size of a point set (the vertices a mesh's triangles use, metres)
    /// with surface area `area_m2`. `None` when there is no point or a
    /// coordinate is not finite.
    pub fn from_points(points: &[[f64; 3]], area_m2: f64) -> Option<ObjectSize> {
        if points.is_empty() || points.iter().flatten().any(|c| !c.is_finite()) {
            return None;
        }
        let dirs = directions();
        // Per direction: (min, argmin, max, argmax).
        let mut ext: Vec<(f64, usize, f64, usize)> =
            vec![(f64::INFINITY, 0, f64::NEG_INFINITY, 0); dirs.len()];
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for (i, p) in points.iter().enumerate() {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
            for (d, e) in dirs.iter().zip(ext.iter_mut()) {
                let s = d[0] * p[0] + d[1] * p[1] + d[2] * p[2];
                if s < e.0 {
                    e.0 = s;
                    e.1 = i;
                }
                if s > e.2 {
                    e.2 = s;
                    e.3 = i;
                }
            }
        }
        let mut extreme: Vec<usize> = ext.iter().flat_map(|e| [e.1, e.3]).collect();
        extreme.sort_unstable();
        extreme.dedup();
        let mut l_ts_m: f64 = 0.0;
        for (k, &i) in extreme.iter().enumerate() {
            for &j in &extreme[k + 1..] {
                l_ts_m = l_ts_m.max(distance_m(points[i], points[j]));
            }
        }
        let extent = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
        let diag = (extent[0].powi(2) + extent[1].powi(2) + extent[2].powi(2)).sqrt();
        Some(ObjectSize {
            l_ts_m,
            extent_m: Some(extent),
            aabb_diagonal_m: Some(diag),
            area_m2,
        })
    }
}

fn distance_m(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Unit directions: 3 axes, 6 face diagonals, 4 body diagonals, then a
/// Fibonacci spiral over the upper hemisphere (a direction and its opposite
/// give the same width).
fn directions() -> Vec<[f64; 3]> {
    let mut v: Vec<[f64; 3]> = vec![
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 0.0, 1.0],
        [1.0, 0.0, -1.0],
        [0.0, 1.0, 1.0],
        [0.0, 1.0, -1.0],
        [1.0, 1.0, 1.0],
        [1.0, 1.0, -1.0],
        [1.0, -1.0, 1.0],
        [-1.0, 1.0, 1.0],
    ];
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    for i in 0..FIBONACCI_DIRECTIONS {
        let z = (i as f64 + 0.5) / FIBONACCI_DIRECTIONS as f64;
        let r = (1.0 - z * z).sqrt();
        let phi = golden * i as f64;
        v.push([r * phi.cos(), r * phi.sin(), z]);
    }
    for d in &mut v {
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        d.iter_mut().for_each(|c| *c /= n);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn box_diameter_is_its_diagonal() {
        let mut pts = Vec::new();
        for x in [0.0, 3.0] {
            for y in [0.0, 4.0] {
                for z in [0.0, 12.0] {
                    pts.push([x, y, z]);
                }
            }
        }
        let s = ObjectSize::from_points(&pts, 1.0).unwrap();
        assert!((s.l_ts_m - 13.0).abs() < 1e-12);
        assert_eq!(s.extent_m, Some([3.0, 4.0, 12.0]));
        assert!((s.aabb_diagonal_m.unwrap() - 13.0).abs() < 1e-12);
    }

    #[test]
    fn sphere_diameter_is_found_within_a_percent() {
        // Points on a unit sphere: the box diagonal is 2 sqrt(3), the diameter 2.
        let mut pts = Vec::new();
        for i in 0..2000 {
            let z = -1.0 + (i as f64 + 0.5) / 1000.0;
            let r = (1.0 - z * z).sqrt();
            let phi = 2.399_963 * i as f64;
            pts.push([r * phi.cos(), r * phi.sin(), z]);
        }
        let s = ObjectSize::from_points(&pts, 4.0 * std::f64::consts::PI).unwrap();
        assert!(s.l_ts_m <= 2.0 + 1e-12 && s.l_ts_m > 1.99, "{}", s.l_ts_m);
        assert!(s.aabb_diagonal_m.unwrap() > 3.4);
    }

    #[test]
    fn empty_or_non_finite_is_none() {
        assert_eq!(ObjectSize::from_points(&[], 1.0), None);
        assert_eq!(ObjectSize::from_points(&[[0.0, f64::NAN, 0.0]], 1.0), None);
        assert_eq!(
            ObjectSize::from_points(&[[1.0, 2.0, 3.0]], 0.0)
                .unwrap()
                .l_ts_m,
            0.0
        );
    }

    proptest! {
        #[test]
        fn estimate_lies_between_true_pairs_and_the_box(
            pts in proptest::collection::vec(
                (-10.0f64..10.0, -10.0f64..10.0, -10.0f64..10.0), 2..40)
        ) {
            let pts: Vec<[f64; 3]> = pts.into_iter().map(|(x, y, z)| [x, y, z]).collect();
            let s = ObjectSize::from_points(&pts, 1.0).unwrap();
            let mut exact: f64 = 0.0;
            for a in &pts {
                for b in &pts {
                    exact = exact.max(distance_m(*a, *b));
                }
            }
            prop_assert!(s.l_ts_m <= exact + 1e-9);
            prop_assert!(s.l_ts_m >= 0.98 * exact, "{} vs {}", s.l_ts_m, exact);
            prop_assert!(s.aabb_diagonal_m.unwrap() >= exact - 1e-9);
        }
    }
}
