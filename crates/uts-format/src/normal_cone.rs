//! The normal cone of a block (format-spec §4.2): a conservative bound on
//! the directions of its triangles' plane normals, for culling a whole block
//! that faces away from the viewer.
//!
//! Stored as an axis of three `i16` (the axis times 32767, rounded) and the
//! cosine of the half opening angle as an `i16` (times 32767, rounded
//! down). The guarantee: for every non-degenerate triangle `[a, b, c]` of
//! the block, with unit plane normal `n = normalize((b - a) x (c - a))`
//! (counter-clockwise, right-handed), `dot(n, axis / |axis|) >=
//! cos_half_angle`. `cos_half_angle = -1` (stored `-32767`) says nothing.

use serde::Serialize;

use crate::lattice::LatticeTriangle;

/// Format constant: fixed-point scale of the stored axis and cosine.
pub const CONE_SCALE: f64 = 32767.0;

/// A cone of normal directions: every triangle normal `n` of the block has
/// `dot(n, axis) >= cos_half_angle`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NormalCone {
    /// Unit axis (normalized from the stored fixed-point axis); zero when
    /// the cone is the whole sphere.
    pub axis: [f32; 3],
    /// Cosine of the half opening angle, in `[-1, 1]`; `-1` means the
    /// cone is the whole sphere (no culling possible).
    pub cos_half_angle: f32,
}

impl NormalCone {
    /// The cone that contains every direction.
    pub const ALL: NormalCone = NormalCone {
        axis: [0.0; 3],
        cos_half_angle: -1.0,
    };

    /// From the stored fixed-point fields (the decoder's reading).
    pub fn from_stored(axis_q: [i16; 3], cos_q: i16) -> NormalCone {
        let a = axis_q.map(|c| c as f64);
        let len = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        if len == 0.0 || cos_q <= -32767 {
            return NormalCone::ALL;
        }
        NormalCone {
            axis: a.map(|c| (c / len) as f32),
            cos_half_angle: (cos_q as f64 / CONE_SCALE) as f32,
        }
    }

    /// True when the cone holds every direction.
    pub fn is_all(&self) -> bool {
        self.cos_half_angle <= -1.0
    }

    /// True when every triangle of the block faces away from direction
    /// `to_viewer` (a unit vector from the block towards the eye), i.e. when
    /// the whole cone lies in the half-space `dot(n, to_viewer) < 0`. Valid
    /// for a parallel projection; for a perspective view test every
    /// direction from the block's bounding box to the eye (or widen the cone
    /// by the box's angular size).
    pub fn all_back_facing(&self, to_viewer: [f32; 3]) -> bool {
        if self.is_all() {
            return false;
        }
        let d =
            self.axis[0] * to_viewer[0] + self.axis[1] * to_viewer[1] + self.axis[2] * to_viewer[2];
        let c = self.cos_half_angle.clamp(-1.0, 1.0);
        let s = (1.0 - c * c).max(0.0).sqrt();
        // Largest dot(n, v) over the cone: cos(angle(axis, v) - half angle).
        let sin_av = (1.0 - d * d).max(0.0).sqrt();
        let max_dot = if c <= d { 1.0 } else { d * c + sin_av * s };
        max_dot < 0.0
    }
}

/// The unit plane normal of a lattice triangle in `f64`, or `None` when it
/// is degenerate (zero area on the lattice).
pub fn triangle_normal(t: &LatticeTriangle) -> Option<[f64; 3]> {
    let p = t.map(|v| v.map(|c| c as f64));
    let u = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
    let w = [p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]];
    let n = [
        u[1] * w[2] - u[2] * w[1],
        u[2] * w[0] - u[0] * w[2],
        u[0] * w[1] - u[1] * w[0],
    ];
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    (len > 0.0).then(|| n.map(|c| c / len))
}

/// The stored fields `(axis_q, cos_q)` of a conservative cone around the
/// triangles' normals.
pub fn cone_of(triangles: &[LatticeTriangle]) -> ([i16; 3], i16) {
    let normals: Vec<[f64; 3]> = triangles.iter().filter_map(triangle_normal).collect();
    let mut s = [0.0f64; 3];
    for n in &normals {
        for k in 0..3 {
            s[k] += n[k];
        }
    }
    let len = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
    if normals.is_empty() || len < 1e-9 * normals.len() as f64 {
        return ([0; 3], -32767);
    }
    let axis_q = s.map(|c| (c / len * CONE_SCALE).round() as i16);
    let a = axis_q.map(|c| c as f64);
    let alen = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    if alen == 0.0 {
        return ([0; 3], -32767);
    }
    let a = a.map(|c| c / alen);
    let min_dot = normals
        .iter()
        .map(|n| n[0] * a[0] + n[1] * a[1] + n[2] * a[2])
        .fold(1.0f64, f64::min);
    // Margin for the decoder's f32 arithmetic and this f64 rounding.
    let cos_q = ((min_dot - 1e-4) * CONE_SCALE).floor().max(-32767.0) as i16;
    (axis_q, cos_q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cone_contains_every_normal() {
        let tris: Vec<LatticeTriangle> = vec![
            [[0, 0, 0], [10, 0, 0], [0, 10, 0]],
            [[0, 0, 0], [10, 0, 1], [0, 10, 3]],
            [[5, 5, 5], [15, 5, 4], [5, 15, 7]],
        ];
        let (a, c) = cone_of(&tris);
        let cone = NormalCone::from_stored(a, c);
        for t in &tris {
            let n = triangle_normal(t).unwrap();
            let d = n[0] * cone.axis[0] as f64
                + n[1] * cone.axis[1] as f64
                + n[2] * cone.axis[2] as f64;
            assert!(
                d >= cone.cos_half_angle as f64,
                "{d} < {}",
                cone.cos_half_angle
            );
        }
        assert!(cone.all_back_facing([0.0, 0.0, -1.0]));
        assert!(!cone.all_back_facing([0.0, 0.0, 1.0]));
    }

    #[test]
    fn closed_shape_gives_the_whole_sphere() {
        let tris: Vec<LatticeTriangle> = vec![
            [[0, 0, 0], [10, 0, 0], [0, 10, 0]],
            [[0, 0, 0], [0, 10, 0], [10, 0, 0]],
        ];
        let (a, c) = cone_of(&tris);
        assert!(NormalCone::from_stored(a, c).is_all());
    }
}
