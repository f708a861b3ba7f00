//! The mesh-wide integer lattice of the packed format.
//!
//! Every vertex is snapped to one lattice for the whole mesh before any
//! delta is taken: `p_m = origin_m + dl_m * q` with integer `q`. `dl_m` is the
//! LSB weight of formula (17), `dl = Lmax / M`. Offsets between lattice points
//! are exact integer differences, so decoding is exact and a vertex shared by
//! several triangles (or blocks) decodes bit-identically. The snapping error is
//! at most `dl/2` per axis.
//!
//! This type is the seam between the packer (`uts-format`) and the renderer
//! (`uts-render`): decoded triangles arrive as [`LatticeTriangle`]s.

use glam::{DVec3, Vec3};
use serde::Serialize;

/// A point of the lattice in LSB steps (integer units of `dl_m`).
pub type LatticePoint = [i32; 3];

/// A triangle as three lattice points, counter-clockwise from outside.
pub type LatticeTriangle = [LatticePoint; 3];

/// One mesh-wide integer lattice: origin (metres) and LSB weight (metres).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Lattice {
    /// World position of lattice point (0, 0, 0), metres in the object
    /// coordinate system.
    pub origin_m: [f64; 3],
    /// Weight of the least significant bit, metres: `dl` of formula (17).
    pub dl_m: f64,
}

impl Lattice {
    /// A lattice with the given origin and LSB weight.
    ///
    /// `dl_m` must be finite and positive; the packer checks this for input
    /// it does not trust.
    pub fn new(origin_m: DVec3, dl_m: f64) -> Lattice {
        Lattice {
            origin_m: origin_m.to_array(),
            dl_m,
        }
    }

    /// Snaps a point in metres to the nearest lattice point (ties away from
    /// zero). Coordinates beyond the `i32` range saturate; the packer checks
    /// the range first.
    pub fn quantize(&self, p_m: Vec3) -> LatticePoint {
        let o = DVec3::from(self.origin_m);
        let q = (p_m.as_dvec3() - o) / self.dl_m;
        [q.x, q.y, q.z].map(|c| c.round() as i32)
    }

    /// The position in metres of a lattice point.
    pub fn dequantize(&self, q: LatticePoint) -> DVec3 {
        DVec3::from(self.origin_m) + DVec3::new(q[0] as f64, q[1] as f64, q[2] as f64) * self.dl_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snapping_error_is_at_most_half_an_lsb() {
        let l = Lattice::new(DVec3::new(-1.0, 0.5, 2.0), 1e-3);
        for i in 0..1000 {
            let p = Vec3::new(
                i as f32 * 0.000_737,
                -(i as f32) * 0.001_3,
                0.25 + i as f32 * 1e-5,
            );
            let back = l.dequantize(l.quantize(p));
            let err = (back - p.as_dvec3()).abs().max_element();
            assert!(err <= 0.5e-3 + 1e-9, "error {err} m above dl/2");
        }
    }
}
