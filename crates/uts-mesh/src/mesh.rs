//! The indexed triangle mesh that every stage of uts reads and writes.

use glam::{DVec3, Vec2, Vec3};
use thiserror::Error;

use crate::Aabb;

/// An indexed triangle mesh.
///
/// Units: positions are metres in the object coordinate system (OCS);
/// normals are unit vectors (not checked on construction); texture
/// coordinates are unitless. Triangles are index triples into the vertex
/// arrays, counter-clockwise when seen from the side the normals face.
///
/// `normals` and `uvs`, when present, have exactly one entry per position.
/// A file with split normals (one position, several normals) is stored with
/// duplicated positions; welding by position (see the `weld` module of the
/// topology code) recovers the shared vertex.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions, metres.
    pub positions: Vec<Vec3>,
    /// Optional per-vertex unit normals, one per position.
    pub normals: Option<Vec<Vec3>>,
    /// Optional per-vertex texture coordinates, one per position.
    pub uvs: Option<Vec<Vec2>>,
    /// Triangles as indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
}

/// A structural problem with a [`Mesh`] found by [`Mesh::validate`].
#[derive(Debug, Error, Clone, PartialEq)]
pub enum MeshError {
    /// The mesh has no triangles.
    #[error("the mesh is empty: it has no triangles")]
    Empty,
    /// A triangle refers to a vertex that does not exist.
    #[error(
        "triangle {triangle} refers to vertex {index}, but there are only {vertex_count} vertices"
    )]
    IndexOutOfRange {
        /// Which triangle.
        triangle: usize,
        /// The bad index.
        index: u32,
        /// How many vertices there are.
        vertex_count: usize,
    },
    /// A position is NaN or infinite.
    #[error("vertex {vertex} has a non-finite coordinate {value:?}")]
    NonFinite {
        /// Which vertex.
        vertex: usize,
        /// Its coordinates.
        value: [f32; 3],
    },
    /// `normals` or `uvs` does not have one entry per position.
    #[error("attribute `{attribute}` has {actual} entries for {expected} positions")]
    AttributeLength {
        /// `normals` or `uvs`.
        attribute: &'static str,
        /// Number of positions.
        expected: usize,
        /// Number of entries in the attribute.
        actual: usize,
    },
}

impl Mesh {
    /// A mesh from positions and triangles, without normals or uvs.
    pub fn new(positions: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Mesh {
        Mesh {
            positions,
            normals: None,
            uvs: None,
            triangles,
        }
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The three corner positions of triangle `t`, metres.
    ///
    /// # Panics
    /// If `t` or one of its indices is out of range; call [`Mesh::validate`]
    /// first on untrusted meshes.
    pub fn corners(&self, t: usize) -> [Vec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// The three corner positions of triangle `t` in `f64`, metres.
    ///
    /// # Panics
    /// As [`Mesh::corners`].
    pub fn corners_f64(&self, t: usize) -> [DVec3; 3] {
        self.corners(t).map(|p| p.as_dvec3())
    }

    /// Bounding box of the positions that triangles use, metres.
    ///
    /// Unreferenced vertices do not count.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for tri in &self.triangles {
            for &i in tri {
                if let Some(p) = self.positions.get(i as usize) {
                    b.grow(p.as_dvec3());
                }
            }
        }
        b
    }

    /// Total surface area in square metres (sum of triangle areas, `f64`).
    pub fn area_m2(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners_f64(t);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// Checks indices, finiteness and attribute lengths; the first problem
    /// found is returned. An empty mesh is an error.
    pub fn validate(&self) -> Result<(), MeshError> {
        if self.triangles.is_empty() {
            return Err(MeshError::Empty);
        }
        let n = self.positions.len();
        for (name, len) in [
            ("normals", self.normals.as_ref().map(Vec::len)),
            ("uvs", self.uvs.as_ref().map(Vec::len)),
        ] {
            if let Some(len) = len {
                if len != n {
                    return Err(MeshError::AttributeLength {
                        attribute: name,
                        expected: n,
                        actual: len,
                    });
                }
            }
        }
        for (v, p) in self.positions.iter().enumerate() {
            if !p.is_finite() {
                return Err(MeshError::NonFinite {
                    vertex: v,
                    value: p.to_array(),
                });
            }
        }
        for (t, tri) in self.triangles.iter().enumerate() {
            for &i in tri {
                if i as usize >= n {
                    return Err(MeshError::IndexOutOfRange {
                        triangle: t,
                        index: i,
                        vertex_count: n,
                    });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_square() -> Mesh {
        Mesh::new(
            vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
    }

    #[test]
    fn area_of_unit_square_is_one() {
        assert!((unit_square().area_m2() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn validate_catches_bad_index_and_nan() {
        let mut m = unit_square();
        assert_eq!(m.validate(), Ok(()));
        m.triangles.push([0, 1, 7]);
        assert!(matches!(
            m.validate(),
            Err(MeshError::IndexOutOfRange {
                triangle: 2,
                index: 7,
                ..
            })
        ));
        m.triangles.pop();
        m.positions[1].x = f32::NAN;
        assert!(matches!(
            m.validate(),
            Err(MeshError::NonFinite { vertex: 1, .. })
        ));
        assert_eq!(Mesh::default().validate(), Err(MeshError::Empty));
    }

    #[test]
    fn bounds_ignore_unreferenced_vertices() {
        let mut m = unit_square();
        m.positions.push(Vec3::splat(100.0));
        assert_eq!(m.bounds().max, [1.0, 1.0, 0.0]);
        assert!((m.bounds().diagonal_m() - 2f64.sqrt()).abs() < 1e-12);
    }
}
