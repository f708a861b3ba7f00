//! The per-frame transform into lattice coordinates (method.md §6: "only the
//! centre of projection and the two planes are transformed into the object's
//! coordinate system").
//!
//! Once per frame, in `f64`: the centre of projection `h` is expressed in
//! lattice units, and the three planes through it — `Pz` (normal `right`,
//! through the central column), `Py` (normal `down`, through the central row)
//! and the plane parallel to the screen (normal `forward`) — become integer
//! coefficient vectors with `K` fraction bits:
//!
//! ```text
//! z'(q) = A_z . (q - h_i) + b_z  =  2^K f  dz(q)     (signed distance to Pz, times f)
//! y'(q) = A_y . (q - h_i) + b_y  =  2^K f  dy(q)     (signed distance to Py, times f)
//! e'(q) = A_e . (q - h_i) + b_e  =  2^K    e(q)      (distance from the eye plane)
//! ```
//!
//! with `q` the vertex's lattice point, `h_i` the eye rounded to the lattice
//! and `b` the rounded contribution of the eye's fractional part; `f` is the
//! focal length in samples, so the pixel size at the vertex is
//! `l = e / f` and `dz / l = z' / e'` (formulas (3)-(6) folded together).
//! Per vertex this costs 9 integer multiplies and 9 adds.
//!
//! `K` is chosen per frame so that nothing overflows `i64` for any vertex
//! inside the scene box (`|q - h| <= R`), including the `<< 7` of the exact
//! rasterizer's sub-sample coordinates: `2^K R (2 f + W + H) <= 2^55`. The
//! coefficients' rounding tilts the planes by at most `2^-(K+1)` rad, i.e.
//! moves a projected point by at most `(f + W + H) 2^-(K+1)` samples; the
//! frame is refused ([`RangeError`]) when that would exceed 1/64 sample.

use glam::DVec3;
use thiserror::Error;
use uts_format::{Lattice, LatticePoint};

use crate::camera::RayGrid;
use crate::framebuffer::DEPTH_FRAC_BITS;

/// The scene is too large for the fixed-point frame at this view.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("scene spans {range_lsb:.3e} lattice steps from the eye, too many for the i64 fixed-point frame at {width} x {height} samples (K = {k_bits} fraction bits, needs >= {needed_bits}); move the eye closer to the object or use a coarser lattice")]
pub struct RangeError {
    /// Largest distance from the eye to the scene box, lattice steps.
    pub range_lsb: f64,
    /// Sample columns.
    pub width: u32,
    /// Sample rows.
    pub height: u32,
    /// Fraction bits the range allows.
    pub k_bits: i32,
    /// Fraction bits needed for 1/64-sample accuracy.
    pub needed_bits: i32,
}

/// An axis-aligned box of lattice points (inclusive corners).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LatticeBox {
    /// Smallest corner.
    pub min: LatticePoint,
    /// Largest corner.
    pub max: LatticePoint,
}

impl LatticeBox {
    /// The smallest box around some triangles; `None` for none.
    pub fn around<'a>(tris: impl IntoIterator<Item = &'a [LatticePoint; 3]>) -> Option<LatticeBox> {
        let mut b: Option<LatticeBox> = None;
        for t in tris {
            for p in t {
                let bb = b.get_or_insert(LatticeBox { min: *p, max: *p });
                for a in 0..3 {
                    bb.min[a] = bb.min[a].min(p[a]);
                    bb.max[a] = bb.max[a].max(p[a]);
                }
            }
        }
        b
    }

    /// True when `q` lies inside the box.
    #[inline]
    pub fn contains(&self, q: &LatticePoint) -> bool {
        (0..3).all(|a| q[a] >= self.min[a] && q[a] <= self.max[a])
    }

    /// True when `other` lies inside this box.
    pub fn contains_box(&self, other: &LatticeBox) -> bool {
        self.contains(&other.min) && self.contains(&other.max)
    }

    /// The eight corners.
    pub fn corners(&self) -> [LatticePoint; 8] {
        let mut c = [[0; 3]; 8];
        for (i, cc) in c.iter_mut().enumerate() {
            for a in 0..3 {
                cc[a] = if i >> a & 1 == 0 {
                    self.min[a]
                } else {
                    self.max[a]
                };
            }
        }
        c
    }
}

/// Per-vertex quantities of stage 1 in fixed point (see the module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct VertexFx {
    /// `2^K f dz`, signed distance to the central-column plane times `f`.
    pub z: i64,
    /// `2^K f dy`, signed distance to the central-row plane times `f`.
    pub y: i64,
    /// `2^K e`, distance from the plane through the eye parallel to the screen.
    pub e: i64,
    /// `q - h` in lattice steps with `DEPTH_FRAC_BITS` fraction bits (for `t`, (10)).
    pub r: [i64; 3],
}

impl VertexFx {
    /// The child vertex at the midpoint of `self` and `other` by formula
    /// (14): every value is the parents' average, an add and a shift.
    #[inline(always)]
    pub fn midpoint(&self, other: &VertexFx) -> VertexFx {
        VertexFx {
            z: (self.z + other.z) >> 1,
            y: (self.y + other.y) >> 1,
            e: (self.e + other.e) >> 1,
            r: [
                (self.r[0] + other.r[0]) >> 1,
                (self.r[1] + other.r[1]) >> 1,
                (self.r[2] + other.r[2]) >> 1,
            ],
        }
    }
}

/// The frame transformed into lattice coordinates.
#[derive(Clone, Debug)]
pub struct LatticeView {
    /// Fraction bits `K` of `z'`, `y'`, `e'`.
    pub k_bits: u32,
    pub(crate) a_z: [i64; 3],
    pub(crate) a_y: [i64; 3],
    pub(crate) a_e: [i64; 3],
    pub(crate) b_z: i64,
    pub(crate) b_y: i64,
    pub(crate) b_e: i64,
    pub(crate) h_i: [i64; 3],
    pub(crate) h_frac_fx: [i64; 3],
    /// Sample columns `W k`.
    pub width: i64,
    /// Sample rows `H k`.
    pub height: i64,
    /// Near plane as `e'`: vertices with `e' <= e_near` are not projected.
    pub e_near: i64,
    /// Eye in lattice units (`f64`, for the exact method's depth and culling).
    pub eye_lsb: DVec3,
    /// The ray grid (basis, focal length) this view was built from.
    pub grid: RayGrid,
    /// The scene box every vertex must lie in.
    pub scene: LatticeBox,
}

impl LatticeView {
    /// Transforms the ray grid into the lattice; `scene` bounds every vertex
    /// that will be drawn (vertices outside it are rejected by the methods).
    pub fn new(
        grid: &RayGrid,
        lattice: &Lattice,
        scene: LatticeBox,
    ) -> Result<LatticeView, RangeError> {
        let eye_lsb = (grid.eye_m - DVec3::from(lattice.origin_m)) / lattice.dl_m;
        let range_lsb = scene
            .corners()
            .iter()
            .map(|c| (DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) - eye_lsb).length())
            .fold(1.0f64, f64::max)
            + 2.0;
        let f = grid.focal_samples;
        let span = 2.0 * f + grid.width as f64 + grid.height as f64;
        let k_bits = (2f64.powi(55) / (range_lsb * span))
            .log2()
            .floor()
            .min(40.0) as i32;
        let needed_bits = (span * 32.0).log2().ceil() as i32;
        if k_bits < needed_bits || !range_lsb.is_finite() {
            return Err(RangeError {
                range_lsb,
                width: grid.width,
                height: grid.height,
                k_bits,
                needed_bits,
            });
        }
        let c = 2f64.powi(k_bits);
        let h_i_f = eye_lsb.round();
        let frac = eye_lsb - h_i_f;
        let coef = |v: DVec3| [v.x, v.y, v.z].map(|x| (x * c).round() as i64);
        let a_z = coef(grid.right * f);
        let a_y = coef(grid.down * f);
        let a_e = coef(grid.forward);
        let off = |a: &[i64; 3]| {
            -(a[0] as f64 * frac.x + a[1] as f64 * frac.y + a[2] as f64 * frac.z).round() as i64
        };
        let fx = (1u64 << DEPTH_FRAC_BITS) as f64;
        Ok(LatticeView {
            k_bits: k_bits as u32,
            b_z: off(&a_z),
            b_y: off(&a_y),
            b_e: off(&a_e),
            a_z,
            a_y,
            a_e,
            h_i: [h_i_f.x as i64, h_i_f.y as i64, h_i_f.z as i64],
            h_frac_fx: [frac.x, frac.y, frac.z].map(|x| (x * fx).round() as i64),
            width: grid.width as i64,
            height: grid.height as i64,
            e_near: ((grid.near_m / lattice.dl_m) * c)
                .ceil()
                .min(i64::MAX as f64 / 4.0) as i64,
            eye_lsb,
            grid: *grid,
            scene,
        })
    }

    /// `q - h` of a vertex in lattice steps with `DEPTH_FRAC_BITS` fraction
    /// bits (3 subtractions and shifts), as in [`VertexFx::r`].
    #[inline(always)]
    pub fn relative(&self, q: &LatticePoint) -> [i64; 3] {
        [
            ((q[0] as i64 - self.h_i[0]) << DEPTH_FRAC_BITS) - self.h_frac_fx[0],
            ((q[1] as i64 - self.h_i[1]) << DEPTH_FRAC_BITS) - self.h_frac_fx[1],
            ((q[2] as i64 - self.h_i[2]) << DEPTH_FRAC_BITS) - self.h_frac_fx[2],
        ]
    }

    /// Stage 1 for one vertex: `z'`, `y'`, `e'` and `q - h` (9 mul, 12 add).
    #[inline(always)]
    pub fn vertex(&self, q: &LatticePoint) -> VertexFx {
        let d0 = q[0] as i64 - self.h_i[0];
        let d1 = q[1] as i64 - self.h_i[1];
        let d2 = q[2] as i64 - self.h_i[2];
        VertexFx {
            z: self.a_z[0] * d0 + self.a_z[1] * d1 + self.a_z[2] * d2 + self.b_z,
            y: self.a_y[0] * d0 + self.a_y[1] * d1 + self.a_y[2] * d2 + self.b_y,
            e: self.a_e[0] * d0 + self.a_e[1] * d1 + self.a_e[2] * d2 + self.b_e,
            r: [
                (d0 << DEPTH_FRAC_BITS) - self.h_frac_fx[0],
                (d1 << DEPTH_FRAC_BITS) - self.h_frac_fx[1],
                (d2 << DEPTH_FRAC_BITS) - self.h_frac_fx[2],
            ],
        }
    }

    /// Stage 1 without `q - h`: `[z', y', e']` of a lattice point (9 mul,
    /// 12 add), the same integers as [`LatticeView::vertex`].
    #[inline(always)]
    pub fn project(&self, q: &LatticePoint) -> [i64; 3] {
        let d0 = q[0] as i64 - self.h_i[0];
        let d1 = q[1] as i64 - self.h_i[1];
        let d2 = q[2] as i64 - self.h_i[2];
        [
            self.a_z[0] * d0 + self.a_z[1] * d1 + self.a_z[2] * d2 + self.b_z,
            self.a_y[0] * d0 + self.a_y[1] * d1 + self.a_y[2] * d2 + self.b_y,
            self.a_e[0] * d0 + self.a_e[1] * d1 + self.a_e[2] * d2 + self.b_e,
        ]
    }

    /// [`LatticeView::pointers`] from `z'`, `y'`, `e'` (`e' > 0`) with one
    /// division: the reciprocal of `2 e'` is shared by both axes
    /// ([`ceil_div_recip`]); the same integers.
    #[inline(always)]
    pub fn pointers_zye(&self, z: i64, y: i64, e: i64) -> (i64, i64) {
        let e2 = 2 * e;
        let inv = 1.0 / e2 as f64;
        (
            ceil_div_recip(2 * z + (self.width - 1) * e, e2, inv),
            ceil_div_recip(2 * y + (self.height - 1) * e, e2, inv),
        )
    }

    /// The largest `|q_a - h_a|` (lattice steps, any axis, the eye rounded
    /// to the lattice) over the points of a box, plus one for the eye's
    /// fractional part.
    pub fn max_offset_lsb(&self, b: &LatticeBox) -> i64 {
        (0..3)
            .map(|a| {
                (b.min[a] as i64 - self.h_i[a])
                    .abs()
                    .max((b.max[a] as i64 - self.h_i[a]).abs())
            })
            .max()
            .unwrap_or(0)
            + 1
    }

    /// Position pointers (5), (6) of a vertex in front of the near plane:
    /// `N = ceil(u - 1/2)` with `u = z'/e' + W/2` the position in samples from
    /// the left edge, computed as `ceil((2 z' + (W - 1) e') / (2 e'))`.
    /// Cell `N` is `(N - 1/2, N + 1/2]`: its borders are ray lines `N - 1` and `N`.
    #[inline(always)]
    pub fn pointers(&self, v: &VertexFx) -> (i64, i64) {
        let e2 = 2 * v.e;
        (
            ceil_div(2 * v.z + (self.width - 1) * v.e, e2),
            ceil_div(2 * v.y + (self.height - 1) * v.e, e2),
        )
    }
}

/// `ceil(a / b)` for `b > 0`, exactly, by integer division.
#[inline(always)]
pub fn ceil_div_int(a: i64, b: i64) -> i64 {
    let q = a / b;
    if a % b > 0 {
        q + 1
    } else {
        q
    }
}

/// `ceil(a / b)` for `b > 0` and `|a| < 2^61`, exactly (the same integer as
/// [`ceil_div_int`], property-tested): the quotient is estimated with one
/// `f64` division (pipelined on a CPU, where a 64-bit integer division is
/// not), truncated, and corrected with integer multiplies to the smallest
/// `q` with `q b >= a` (the estimate is within 2 of it). Estimates beyond
/// `2^40` (vertices far off-screen) take the integer division.
#[inline(always)]
pub fn ceil_div(a: i64, b: i64) -> i64 {
    let est = a as f64 / b as f64;
    if est.abs() > (1u64 << 40) as f64 {
        return ceil_div_int(a, b);
    }
    let mut q = est as i64;
    if q * b < a {
        q += 1;
        if q * b < a {
            q += 1;
        }
    } else if (q - 1) * b >= a {
        q -= 1;
        if (q - 1) * b >= a {
            q -= 1;
        }
    }
    q
}

/// `ceil(a / b)` for `b > 0` and `|a| < 2^61` given `inv = 1.0 / b as f64`,
/// exactly (the same integer as [`ceil_div_int`], property-tested), without
/// a division or a branch: while `|a * inv| <= 2^40` (three roundings of
/// relative size `2^-53` leave it within `2^-11` of `a / b`) its nearest
/// integer `q` (by the `1.5 * 2^52` addition) is within 1 of `a / b`, so the
/// remainder `r = a - q b` lies in `(-2b, 2b)` and `ceil(a / b) = q +
/// ceil(r / b)` with `ceil(r / b) = [r > 0] + [r > b] - [r <= -b]`: one
/// multiply and three compares. Larger estimates take the integer division.
#[inline(always)]
pub fn ceil_div_recip(a: i64, b: i64, inv: f64) -> i64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    let x = a as f64 * inv;
    if x.abs() > (1u64 << 40) as f64 {
        return ceil_div_int(a, b);
    }
    let q = ((x + MAGIC).to_bits() as i64).wrapping_sub(MAGIC.to_bits() as i64);
    let r = a - q * b;
    q + (r > 0) as i64 + (r > b) as i64 - (r <= -b) as i64
}

/// Squared distance `|q - h|^2` of formula (10) from a vertex's `r`, in the
/// units of [`crate::framebuffer::depth_key`].
#[inline(always)]
pub fn t2(r: &[i64; 3]) -> u128 {
    let s = |x: i64| (x as i128 * x as i128) as u128;
    s(r[0]) + s(r[1]) + s(r[2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;

    #[test]
    fn pointers_put_cell_borders_on_ray_lines() {
        // Eye at z = 10 looking down -z, 90 deg fov, 4 x 4 px: f = 2 samples,
        // at depth e = 10 one sample is 5 m wide; rays at x = -7.5, -2.5, 2.5, 7.5 m.
        let cam = Camera::new(
            DVec3::new(0.0, 0.0, 10.0),
            DVec3::ZERO,
            DVec3::Y,
            90.0,
            4,
            4,
        );
        let grid = cam.ray_grid(1).unwrap();
        let lat = Lattice::new(DVec3::ZERO, 0.5);
        let scene = LatticeBox {
            min: [-100; 3],
            max: [100; 3],
        };
        let v = LatticeView::new(&grid, &lat, scene).unwrap();
        let n = |x_m: f64| v.pointers(&v.vertex(&[(x_m / 0.5) as i32, 0, 0])).0;
        // On ray line 1 (x = -2.5 m) the vertex is in cell 1; just right of it, cell 2.
        assert_eq!(n(-2.5), 1);
        assert_eq!(n(-2.0), 2);
        assert_eq!(n(2.5), 2);
        assert_eq!(n(3.0), 3);
        assert_eq!(n(-8.0), 0);
        assert_eq!(n(8.0), 4);
    }

    proptest::proptest! {
        #[test]
        fn float_assisted_ceil_div_is_exact(a in -(1i64 << 57)..(1i64 << 57), b in 1i64..(1i64 << 57), small in 1i64..1000) {
            proptest::prop_assert_eq!(ceil_div(a, b), ceil_div_int(a, b));
            proptest::prop_assert_eq!(ceil_div(a, small), ceil_div_int(a, small));
            let near = (b >> 8) * (a % 1000); // an exact multiple, |near| < 2^59
            let bb = (b >> 8).max(1);
            proptest::prop_assert_eq!(ceil_div(near, bb), ceil_div_int(near, bb));
            proptest::prop_assert_eq!(ceil_div(near + 1, bb), ceil_div_int(near + 1, bb));
            proptest::prop_assert_eq!(ceil_div(near - 1, bb), ceil_div_int(near - 1, bb));
            for (x, y) in [(a, b), (a, small), (near, bb), (near + 1, bb), (near - 1, bb)] {
                proptest::prop_assert_eq!(ceil_div_recip(x, y, 1.0 / y as f64), ceil_div_int(x, y));
            }
        }
    }

    #[test]
    fn ceil_div_rounds_up_for_both_signs() {
        assert_eq!(ceil_div(7, 2), 4);
        assert_eq!(ceil_div(-7, 2), -3);
        assert_eq!(ceil_div(6, 2), 3);
        assert_eq!(ceil_div(-6, 2), -3);
        assert_eq!(ceil_div(0, 5), 0);
    }

    #[test]
    fn huge_scenes_are_refused_not_overflowed() {
        let cam = Camera::new(
            DVec3::new(0.0, 0.0, 10.0),
            DVec3::ZERO,
            DVec3::Y,
            40.0,
            1024,
            768,
        );
        let grid = cam.ray_grid(4).unwrap();
        let lat = Lattice::new(DVec3::ZERO, 1e-6);
        let scene = LatticeBox {
            min: [i32::MIN; 3],
            max: [i32::MAX; 3],
        };
        assert!(LatticeView::new(&grid, &lat, scene).is_err());
    }
}
