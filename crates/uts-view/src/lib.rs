//! The visualization-system (VS) model of uts: view profiles and every
//! formula of method.md §2, §4 and §5, plus the article's Tables 1 and 2.
//!
//! A UTS ("ultimate triangulated surface") is a mesh whose every edge is so
//! short that, seen from `Dmin` or further, it subtends less than the allowed
//! angular error `alpha`. This crate turns a screen and a distance into the
//! numbers the rest of the pipeline needs: the edge bound `Lmax` for
//! `uts-subdiv`, the lattice step `dl` and the bit widths for `uts-format`,
//! the ray spacing for `uts-render`.
//!
//! # API (stable; other crates call it)
//! - [`ViewProfile`]: `screen_px`, `beta_rad`, `alpha_rad`, `dmin_m:
//!   Option<f64>`, `m`, `frame_s`; [`ViewProfile::article`] is the article's
//!   example (1024 x 768, `beta = 0.75 rad`, `alpha = 1/1024 rad`, `M = 25`,
//!   33 ms). [`ViewSpec`] is one layer (built-in, TOML file, flags) with
//!   [`ViewSpec::load`], [`ViewSpec::overlay`], [`ViewSpec::resolve`];
//!   errors are [`ViewError`].
//! - [`AlphaFrom`]: `alpha` from the screen (`uniform` = the article's,
//!   `centre`, `corner` = the default derivation; see [`profile`]).
//! - Formulas ([`formulas`]): [`lmax_m`] (1), [`dmin_fit_m`] (15),
//!   [`n_vertex_bits`] (16), [`dl_m`] (17), [`n_offset_bits`] (18),
//!   [`ideal_triangle_count`] (19), [`bandwidth_bytes_per_s`] and
//!   [`triangles_per_frame`] (20), [`sierpinski_levels`] (13) with its
//!   derivation, [`pixel_size_m`], [`lattice_bits`], [`ceil_log2`].
//! - [`RecordBits`]: what a following-triangle record of format (2) needs
//!   (signed offset components plus strip control) against the article's
//!   16 bits.
//! - [`ObjectSize`] (`l_TS`, extents, area) and [`Budget`]: all of the above
//!   for one object under one profile, with footprint, bandwidth and the
//!   objects per bus of Table 1 ([`TABLE1_BUSES`], [`Bus`]).
//! - [`tables::table1`], [`tables::table2`]: the article's tables
//!   recomputed, each cell beside the printed value.
//!
//! Units are in every name: `_m` metres, `_m2` square metres, `_rad`
//! radians, `_px` pixels, `_s` seconds, `_bits`, `_bytes`.
#![deny(missing_docs)]

pub mod alpha;
pub mod budget;
pub mod bus;
pub mod formulas;
pub mod object_size;
pub mod profile;
pub mod record;
pub mod tables;

pub use alpha::AlphaFrom;
pub use budget::{Budget, BusFit, LayoutCost, SubdivisionEstimate, TABLE2_BYTES_PER_TRIANGLE};
pub use bus::{Bus, MB_BYTES, MIB_BYTES, TABLE1_BUSES};
pub use formulas::{
    bandwidth_bytes_per_s, ceil_log2, continuous_subdivided_count, dl_m, dmin_fit_m,
    equilateral_area_m2, ideal_triangle_count, lattice_bits, lmax_m, n_offset_bits, n_vertex_bits,
    pixel_size_m, sierpinski_levels, sierpinski_triangle_count, triangles_per_frame,
};
pub use object_size::ObjectSize;
pub use profile::{AlphaSource, DminSource, ViewError, ViewProfile, ViewSpec};
pub use record::{RecordBits, ARTICLE_RECORD_BITS, STRIP_CONTROL_BITS};
