//! Indexed triangle meshes for uts.
//!
//! This crate is the bottom geometry layer of the pipeline
//! (mesh → subdivide → pack → stream → render). It owns:
//!
//! - [`Mesh`]: positions (metres, object coordinate system), optional
//!   per-vertex normals and texture coordinates, and triangles as index
//!   triples, counter-clockwise seen from outside.
//! - [`Aabb`]: axis-aligned bounds in metres.
//! - [`weld`]: welding by exact position.
//! - [`topology`]: edge adjacency, boundary and non-manifold edges,
//!   components, boundary loops, Euler characteristic.
//! - [`cpu_clock`]: the calling thread's CPU time, for the benchmarks'
//!   per-core figures.
//! - [`procedural`]: icosahedron, icosphere, UV sphere, torus, cubes (shared
//!   and split normals), open grid, for self-contained tests.
//!
//! Positions are stored as `f32` (12 bytes a vertex) so that meshes of
//! several million triangles stay well below 64 bytes per triangle;
//! measures that accumulate (area, lengths) are computed in `f64`.
#![deny(missing_docs)]

mod aabb;
pub mod cpu_clock;
mod mesh;
pub mod procedural;
pub mod topology;
pub mod weld;

pub use aabb::Aabb;
pub use mesh::{Mesh, MeshError};
pub use topology::{Edge, Edges, TopologySummary};
pub use weld::{weld_by_position, Welded};
