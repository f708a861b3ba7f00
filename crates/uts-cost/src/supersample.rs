//! The supersampling degree `S_d` of (21a), (21b): the number of Sierpinski
//! levels, so that one pixel holds `4^S` sample rays (Table 2's `N_sub` =
//! 1, 4, 16 are `S` = 0, 1, 2).

use serde::Serialize;

use crate::error::CostError;
use crate::table3::Sierpinski;

/// Supersampling as a number of levels `S` (`4^S` samples per pixel).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub struct Levels(u32);

impl Levels {
    /// No supersampling.
    pub const NONE: Levels = Levels(0);

    /// `S` levels; an error above [`Sierpinski::MAX_LEVELS`].
    pub fn new(levels: u32) -> Result<Levels, CostError> {
        if levels > Sierpinski::MAX_LEVELS {
            return Err(CostError::Levels {
                levels,
                max: Sierpinski::MAX_LEVELS,
            });
        }
        Ok(Levels(levels))
    }

    /// From a sample count per pixel (`N_sub`), which must be a power of 4.
    pub fn from_samples(samples: u64) -> Result<Levels, CostError> {
        if samples == 0 || !samples.is_power_of_two() || samples.trailing_zeros() % 2 != 0 {
            return Err(CostError::Supersample { samples });
        }
        Levels::new(samples.trailing_zeros() / 2)
    }

    /// `S`.
    pub fn get(self) -> u32 {
        self.0
    }

    /// Samples per pixel `4^S` (= `N_sub`).
    pub fn samples(self) -> u64 {
        1u64 << (2 * self.0)
    }

    /// Samples per pixel axis `2^S`.
    pub fn per_axis(self) -> u64 {
        1u64 << self.0
    }

    /// Sierpinski counts at this level.
    pub fn sierpinski(self) -> Sierpinski {
        // In range by construction.
        Sierpinski::new(self.0).unwrap_or(Sierpinski {
            levels: 0,
            vertices: 3,
            triangles: 1,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_counts_map_to_levels() {
        assert_eq!(Levels::from_samples(1).unwrap().get(), 0);
        assert_eq!(Levels::from_samples(4).unwrap().get(), 1);
        assert_eq!(Levels::from_samples(16).unwrap().get(), 2);
        assert_eq!(Levels::from_samples(64).unwrap().samples(), 64);
        for bad in [0, 2, 3, 8, 32, 5] {
            assert!(Levels::from_samples(bad).is_err(), "{bad}");
        }
        assert!(Levels::new(25).is_err());
    }
}
