//! Operation counts by kind (the columns of the article's Table 3: add, mul,
//! div, cmp, shift) and the two classes Fig. 2 compares: arithmetic-logic
//! operations (add, cmp, shift) and multiplicative ones (mul, div).

use std::ops::{Add, AddAssign, Mul};

use serde::Serialize;

/// A number of operations of each kind. Counts are `f64` so that they can be
/// scaled by fractional averages (triangles per ray) and still hold the
/// article's totals (up to about `1e15`) exactly while they are integers.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct OpCounts {
    /// Integer (proposed) or floating-point (SaarCOR) additions/subtractions.
    pub add: f64,
    /// Multiplications.
    pub mul: f64,
    /// Divisions.
    pub div: f64,
    /// Comparisons.
    pub cmp: f64,
    /// Shifts.
    pub shift: f64,
}

impl OpCounts {
    /// No operations.
    pub const ZERO: OpCounts = OpCounts::new(0.0, 0.0, 0.0, 0.0, 0.0);

    /// A count from its five columns, in Table 3's order.
    pub const fn new(add: f64, mul: f64, div: f64, cmp: f64, shift: f64) -> OpCounts {
        OpCounts {
            add,
            mul,
            div,
            cmp,
            shift,
        }
    }

    /// All operations together.
    pub fn total(&self) -> f64 {
        self.add + self.mul + self.div + self.cmp + self.shift
    }

    /// Arithmetic-logic operations: add + cmp + shift.
    pub fn alu(&self) -> f64 {
        self.add + self.cmp + self.shift
    }

    /// Multiplicative operations: mul + div.
    pub fn multiplicative(&self) -> f64 {
        self.mul + self.div
    }

    /// The count of one class.
    pub fn class(&self, c: OpClass) -> f64 {
        match c {
            OpClass::All => self.total(),
            OpClass::Alu => self.alu(),
            OpClass::Multiplicative => self.multiplicative(),
        }
    }
}

impl Add for OpCounts {
    type Output = OpCounts;
    fn add(self, o: OpCounts) -> OpCounts {
        OpCounts::new(
            self.add + o.add,
            self.mul + o.mul,
            self.div + o.div,
            self.cmp + o.cmp,
            self.shift + o.shift,
        )
    }
}

impl AddAssign for OpCounts {
    fn add_assign(&mut self, o: OpCounts) {
        *self = *self + o;
    }
}

impl Mul<f64> for OpCounts {
    type Output = OpCounts;
    fn mul(self, k: f64) -> OpCounts {
        OpCounts::new(
            self.add * k,
            self.mul * k,
            self.div * k,
            self.cmp * k,
            self.shift * k,
        )
    }
}

/// Which operations a ratio counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OpClass {
    /// Every operation (the headline `K_op`).
    All,
    /// add + cmp + shift.
    Alu,
    /// mul + div.
    Multiplicative,
}

impl OpClass {
    /// Every class, headline first.
    pub const ALL: [OpClass; 3] = [OpClass::All, OpClass::Alu, OpClass::Multiplicative];

    /// Name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            OpClass::All => "all",
            OpClass::Alu => "alu",
            OpClass::Multiplicative => "multiplicative",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_partition_the_total() {
        let o = OpCounts::new(1.0, 2.0, 3.0, 4.0, 5.0);
        assert_eq!(o.total(), 15.0);
        assert_eq!(o.alu() + o.multiplicative(), o.total());
        assert_eq!((o + o).total(), 30.0);
        assert_eq!((o * 0.5).mul, 1.0);
    }
}
