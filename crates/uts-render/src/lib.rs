//! Streaming renderer for packed UTS (method.md §6, §7).
//!
//! Triangles arrive as blocks of lattice triangles (`uts_format`) from any
//! decoder and are drawn into one shared frame buffer without an
//! acceleration structure:
//!
//! - [`Method::Paper`]: the article's stages 1-4 in integer arithmetic
//!   (transform.rs, paper.rs) with Sierpinski subdivision on the fly
//!   (sierpinski.rs, formulas (13), (14)); paper-profile blocks decoded
//!   straight into its vertex list (`uts_format::IndexedStrips`) are drawn
//!   by paper_strips.rs;
//! - [`Method::Exact`]: the same stream rasterized with integer edge
//!   functions and a top-left rule (exact.rs);
//! - [`Method::Reference`]: Möller-Trumbore over a BVH in floating point
//!   (reference.rs, bvh.rs), the ground truth and speed baseline.
//!
//! [`compare::compare`] measures any frame against the reference: holes,
//! spills, depth and normal error, share within bound (11).
//!
//! ```
//! use glam::DVec3;
//! use uts_render::{render_triangles, Camera, RenderOptions, quantize::quantize_mesh};
//! let mesh = uts_mesh::procedural::icosphere(3);
//! let (lattice, tris) = quantize_mesh(&mesh, 1e-3).unwrap();
//! let cam = Camera::new(DVec3::new(0.0, 0.0, 4.0), DVec3::ZERO, DVec3::Y, 40.0, 64, 48);
//! let out = render_triangles(&cam, &lattice, &tris, RenderOptions::default()).unwrap();
//! assert!(out.stats.samples_covered > 0);
//! ```
#![deny(missing_docs)]
// Loops over the three coordinate axes index several arrays at once.
#![allow(clippy::needless_range_loop)]

pub mod bvh;
pub mod camera;
pub mod compare;
pub mod counters;
pub mod cpu_features;
pub mod cull;
pub mod exact;
pub mod frame;
pub mod framebuffer;
pub mod hit_pass;
pub mod image_out;
pub mod normal_code;
pub mod options;
pub mod paper;
pub mod paper_strips;
pub mod quantize;
pub mod reference;
pub mod renderer;
pub mod shade;
pub mod sierpinski;
#[cfg(test)]
mod test_walk;
pub mod transform;
pub mod triangle;
pub mod triangle_pass;
pub mod vertex_pass;

pub use camera::{Camera, CameraError, RayGrid};
pub use compare::{compare, Accuracy};
pub use counters::Counters;
pub use cull::{BlockBounds, NormalCone};
pub use frame::{Frame, Hit};
pub use options::{FaceCulling, Method, RenderOptions, Subdivision, Supersample};
pub use renderer::{
    render_triangles, FetchBuffers, Fetched, RenderError, RenderStats, Rendered, StreamRenderer,
};
pub use transform::{LatticeBox, LatticeView};
