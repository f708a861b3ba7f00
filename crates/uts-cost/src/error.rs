//! Errors of the cost model and the simulator: every untrusted parameter is
//! checked, and a bad one is reported with its name, value and a hint.

use thiserror::Error;

/// What went wrong.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CostError {
    /// A model parameter is NaN, infinite, negative or otherwise unusable.
    #[error("parameter {name} = {value} is not usable: {hint}")]
    Parameter {
        /// The parameter's name as the CLI and reports spell it.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must be.
        hint: &'static str,
    },
    /// A supersampling sample count that is not a power of four.
    #[error("supersampling {samples} samples per pixel is not a power of 4 (1, 4, 16, 64, ...); the article's Sierpinski subdivision quarters a triangle per level")]
    Supersample {
        /// Samples per pixel given.
        samples: u64,
    },
    /// More Sierpinski levels than the model holds.
    #[error("{levels} Sierpinski levels is more than the model's {max}")]
    Levels {
        /// Levels asked for.
        levels: u32,
        /// Largest allowed.
        max: u32,
    },
}

/// Checks that `value` is finite and at least `min`.
pub fn check_at_least(
    name: &'static str,
    value: f64,
    min: f64,
    hint: &'static str,
) -> Result<f64, CostError> {
    if value.is_finite() && value >= min {
        Ok(value)
    } else {
        Err(CostError::Parameter { name, value, hint })
    }
}
