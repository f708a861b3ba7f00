//! Uniform grid hash of 2D points answering "is any stored point closer
//! than `sep`?" exactly as a linear scan would, in time proportional to the
//! points in the neighbouring cells (used by the refinement of
//! [`crate::tessellate`] to keep its candidates apart).
//!
//! Cells are squares of side `sep`. The cells searched for a query `m` span
//! `floor((m - sep) / sep) ..= floor((m + sep) / sep)` on each axis, both
//! bounds computed in floating point: rounding is monotone, so every stored
//! point with `|p - m| < sep` on an axis lies in that span, and a point at
//! computed distance `< sep` has `|p - m| < sep` on both axes. The answer is
//! therefore bit-for-bit the linear scan's `any(|p| p.distance(m) < sep)`.

use std::collections::HashMap;

use glam::DVec2;

/// Points bucketed by cell of side `sep`.
#[derive(Debug, Default)]
pub struct PointGrid {
    sep: f64,
    cells: HashMap<(i64, i64), Vec<DVec2>>,
}

impl PointGrid {
    /// Empties the grid and sets the separation (`sep > 0`, finite).
    pub fn reset(&mut self, sep: f64) {
        self.sep = sep;
        self.cells.clear();
    }

    fn cell(&self, x: f64) -> i64 {
        (x / self.sep).floor() as i64
    }

    /// Stores `p`.
    pub fn insert(&mut self, p: DVec2) {
        let key = (self.cell(p.x), self.cell(p.y));
        self.cells.entry(key).or_default().push(p);
    }

    /// True when a stored point `p` has `p.distance(m) < sep`.
    pub fn any_closer(&self, m: DVec2) -> bool {
        let s = self.sep;
        let (x0, x1) = (self.cell(m.x - s), self.cell(m.x + s));
        let (y0, y1) = (self.cell(m.y - s), self.cell(m.y + s));
        for cx in x0..=x1 {
            for cy in y0..=y1 {
                if let Some(v) = self.cells.get(&(cx, cy)) {
                    if v.iter().any(|p| p.distance(m) < s) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// The grid answers exactly as the linear scan, also for points on
        /// cell borders and at distance exactly `sep`.
        #[test]
        fn matches_linear_scan(
            sep in 0.01f64..3.0,
            pts in proptest::collection::vec((-20i32..20, -20i32..20, 0.0f64..1.0), 1..60),
            queries in proptest::collection::vec((-20i32..20, -20i32..20, 0.0f64..1.0), 1..60),
        ) {
            // Half the coordinates on exact multiples of sep (cell borders).
            let to_p = |(i, j, f): (i32, i32, f64), sep: f64| {
                let snap = f < 0.5;
                let x = i as f64 * sep * 0.5 + if snap { 0.0 } else { f * sep };
                let y = j as f64 * sep * 0.5 + if snap { 0.0 } else { f * 0.37 * sep };
                DVec2::new(x, y)
            };
            let mut g = PointGrid::default();
            g.reset(sep);
            let mut placed = Vec::new();
            for &p in &pts {
                let p = to_p(p, sep);
                g.insert(p);
                placed.push(p);
            }
            for &q in &queries {
                let m = to_p(q, sep);
                let lin = placed.iter().any(|p: &DVec2| p.distance(m) < sep);
                proptest::prop_assert_eq!(g.any_closer(m), lin);
            }
        }
    }
}
