//! Axis-aligned bounding boxes in metres.

use glam::{DVec3, Vec3};
use serde::Serialize;

/// An axis-aligned bounding box, in metres in the object coordinate system.
///
/// An empty box has `min > max` on every axis; [`Aabb::is_empty`] tells.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Aabb {
    /// Smallest corner, metres.
    pub min: [f64; 3],
    /// Largest corner, metres.
    pub max: [f64; 3],
}

impl Default for Aabb {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl Aabb {
    /// The empty box (contains nothing; any point grows it).
    pub const EMPTY: Aabb = Aabb {
        min: [f64::INFINITY; 3],
        max: [f64::NEG_INFINITY; 3],
    };

    /// The smallest box holding every point.
    pub fn from_points<'a>(points: impl IntoIterator<Item = &'a Vec3>) -> Aabb {
        let mut b = Aabb::EMPTY;
        for p in points {
            b.grow(p.as_dvec3());
        }
        b
    }

    /// Grows the box to hold `p` (metres).
    pub fn grow(&mut self, p: DVec3) {
        self.min = DVec3::from(self.min).min(p).to_array();
        self.max = DVec3::from(self.max).max(p).to_array();
    }

    /// True when the box holds no point.
    pub fn is_empty(&self) -> bool {
        (0..3).any(|a| self.min[a] > self.max[a])
    }

    /// Edge lengths of the box in metres (zero for an empty box).
    pub fn extent_m(&self) -> DVec3 {
        if self.is_empty() {
            return DVec3::ZERO;
        }
        DVec3::from(self.max) - DVec3::from(self.min)
    }

    /// Length of the box diagonal in metres (zero for an empty box).
    pub fn diagonal_m(&self) -> f64 {
        self.extent_m().length()
    }

    /// The largest edge of the box in metres: the object's size `l_TS`
    /// in the method's formulas (15) and (16) when taken along the axes.
    pub fn largest_side_m(&self) -> f64 {
        self.extent_m().max_element()
    }

    /// Centre of the box in metres.
    pub fn center_m(&self) -> DVec3 {
        (DVec3::from(self.max) + DVec3::from(self.min)) * 0.5
    }
}
