//! The visualization-system (VS) model: view profiles and formulas (1), (15)-(20).
#![deny(missing_docs)]
