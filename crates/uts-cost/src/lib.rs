//! The article's operation-count cost model against SaarCOR and a
//! cycle-level model of its special processor.
//!
//! - [`table3`]: Table 3, operations per block; Sierpinski vertex and
//!   triangle counts.
//! - [`proposed`](mod@proposed): formula (21a); [`saarcor`](mod@saarcor): formula (21b); [`kop`]:
//!   formula (22), `K_op`, per operation class; [`scenes`]: Fig. 2's ideal
//!   case, "cruiser" and "office".
//! - [`datapath`]: what the special processor computes per triangle (the
//!   renderer's arithmetic, subdivision with all children at once);
//!   [`pipeline`]: its 5-stage pipeline clock by clock; [`simulate`]: both
//!   driven by a triangle stream and checked against the software renderer;
//!   [`source`]: a packed file as that stream, with the default camera.
//! - [`measure`]: the renderer's counted operations per block of Table 3
//!   beside (21a); [`realtime`]: units, clock and bus for 30 frames per
//!   second on Table 2's scenes from simulated clocks per triangle.
//!
//! The printed formulas are garbled; the reconstruction and its reasoning
//! are in `docs/cost.md`.
#![deny(missing_docs)]

pub mod datapath;
pub mod error;
pub mod kop;
pub mod measure;
pub mod ops;
pub mod pipeline;
pub mod proposed;
pub mod realtime;
pub mod saarcor;
pub mod scenes;
pub mod simulate;
pub mod source;
pub mod supersample;
pub mod table3;

pub use error::CostError;
pub use kop::{k_op, sweep, Kop, KopPoint};
pub use ops::{OpClass, OpCounts};
pub use proposed::{proposed, ProposedCost, ProposedParams};
pub use saarcor::{saarcor, SaarcorCost, SaarcorParams};
pub use scenes::{ArticleScene, Scene};
pub use supersample::Levels;
