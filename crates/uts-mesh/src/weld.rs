//! Welding by position: vertices with bit-identical coordinates become one.
//!
//! Files often store one position several times (split normals at hard
//! edges, UV seams, glTF primitives). Topology (adjacency, closedness,
//! boundary loops) is only meaningful after welding. Welding is exact: two
//! positions weld when their `f32` coordinates are equal (`-0.0 == 0.0`);
//! nothing is moved. Use a tolerance-based snap before this if a file's
//! duplicates differ by rounding.

use std::collections::HashMap;

use glam::Vec3;

use crate::Mesh;

/// A welded mesh and the map from the input's vertices to it.
#[derive(Clone, Debug)]
pub struct Welded {
    /// The mesh with one vertex per distinct position. Triangles keep their
    /// order and corner order, so triangle `t` corner `k` of the input is
    /// triangle `t` corner `k` here. Per-vertex attributes are dropped
    /// (`normals` and `uvs` are `None`): they may differ between the merged
    /// vertices; read them per corner through [`Welded::vertex_of`] and the
    /// input's triangles.
    pub mesh: Mesh,
    /// For every input vertex, the welded vertex it became.
    pub vertex_of: Vec<u32>,
}

fn key(p: Vec3) -> [u32; 3] {
    // +0.0 and -0.0 are one position.
    p.to_array().map(|c| if c == 0.0 { 0 } else { c.to_bits() })
}

/// Welds vertices with identical positions. New vertex order is the order of
/// first appearance in the input's vertex array, so the result is
/// deterministic.
pub fn weld_by_position(mesh: &Mesh) -> Welded {
    let mut index: HashMap<[u32; 3], u32> = HashMap::with_capacity(mesh.positions.len());
    let mut positions = Vec::new();
    let vertex_of: Vec<u32> = mesh
        .positions
        .iter()
        .map(|&p| {
            *index.entry(key(p)).or_insert_with(|| {
                positions.push(p);
                (positions.len() - 1) as u32
            })
        })
        .collect();
    let triangles = mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| vertex_of.get(i as usize).copied().unwrap_or(u32::MAX)))
        .collect();
    Welded {
        mesh: Mesh::new(positions, triangles),
        vertex_of,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicated_positions_weld_and_signed_zero_is_one_position() {
        let m = Mesh::new(
            vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
                Vec3::new(-0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
            ],
            vec![[0, 1, 2], [3, 5, 4]],
        );
        let w = weld_by_position(&m);
        assert_eq!(w.mesh.positions.len(), 4);
        assert_eq!(w.vertex_of, vec![0, 1, 2, 0, 1, 3]);
        assert_eq!(w.mesh.triangles, vec![[0, 1, 2], [0, 3, 1]]);
    }
}
