//! Meshes to lattice triangles and back, for renderers fed from a mesh in
//! memory (tests, benches, `uts render` on a mesh file): the mesh is snapped
//! to one mesh-wide lattice (uts_format::Lattice, snapping error at most
//! `dl/2` per axis) exactly as the packer does.

use glam::DVec3;
use thiserror::Error;
use uts_format::{Lattice, LatticeTriangle};
use uts_mesh::{Mesh, MeshError};

/// Why a mesh cannot be put on a lattice.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum QuantizeError {
    /// The mesh itself is invalid.
    #[error("mesh is invalid: {0}")]
    Mesh(#[from] MeshError),
    /// The step is not positive and finite.
    #[error("lattice step {0} m must be positive and finite")]
    Step(f64),
    /// The mesh spans more lattice steps than an `i32` holds.
    #[error(
        "mesh spans {steps:.3e} lattice steps of {dl_m} m, more than 2^31 - 1; use a larger step"
    )]
    Range {
        /// Steps along the largest axis.
        steps: f64,
        /// The step asked for.
        dl_m: f64,
    },
}

/// Snaps a mesh to a lattice with step `dl_m` and origin at its bounding
/// box's smallest corner.
pub fn quantize_mesh(
    mesh: &Mesh,
    dl_m: f64,
) -> Result<(Lattice, Vec<LatticeTriangle>), QuantizeError> {
    mesh.validate()?;
    if !(dl_m > 0.0 && dl_m.is_finite()) {
        return Err(QuantizeError::Step(dl_m));
    }
    let b = mesh.bounds();
    let steps = b.largest_side_m() / dl_m;
    if steps >= i32::MAX as f64 - 2.0 {
        return Err(QuantizeError::Range { steps, dl_m });
    }
    let lattice = Lattice::new(DVec3::from(b.min), dl_m);
    let q: Vec<[i32; 3]> = mesh
        .positions
        .iter()
        .map(|p| lattice.quantize(*p))
        .collect();
    let tris = mesh
        .triangles
        .iter()
        .map(|t| [q[t[0] as usize], q[t[1] as usize], q[t[2] as usize]])
        .collect();
    Ok((lattice, tris))
}

/// The decoded mesh: lattice triangles back to metres (unshared corners).
pub fn dequantize(lattice: &Lattice, tris: &[LatticeTriangle]) -> Mesh {
    let positions = tris
        .iter()
        .flat_map(|t| t.iter().map(|&q| lattice.dequantize(q).as_vec3()))
        .collect();
    let triangles = (0..tris.len() as u32)
        .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
        .collect();
    Mesh::new(positions, triangles)
}
