//! The bits one "following triangle" record of format (2) really needs:
//! a signed 3-D offset `Nv` plus strip control (method.md §4, "open, and
//! worth checking").
//!
//! Formula (18) counts `n_offset = ceil(log2 M)` bits, the *magnitude* of one
//! component. A component of an offset between two lattice points is signed,
//! and snapping both ends to the lattice (each by at most `dl/2`) can grow
//! it from `M` to `floor(M) + 1` LSB steps. A two's-complement field for
//! `[-K, K]` needs `ceil(log2(K + 1)) + 1` bits: 6 for the article's `M = 25`
//! (`K = 26`). A generalized strip also needs, per triangle, one bit saying
//! which of the two free edges of the new triangle the next one continues
//! from; strip starts are counted per strip (a base triangle), not per
//! record. So the record needs `3 * 6 + 1 = 19` bits for `M = 25`, not the
//! article's 16; a 16-bit record holds this only for `M <= 14`.

use serde::Serialize;

use crate::formulas::ceil_log2;

/// Record size the article states for each following triangle, bits
/// (`VT = 16 bits`).
pub const ARTICLE_RECORD_BITS: u32 = 16;

/// Strip-control bits per record of a generalized strip: one bit choosing
/// the edge `(v1, v3)` or `(v2, v3)` that the next triangle shares.
pub const STRIP_CONTROL_BITS: u32 = 1;

/// What one following-triangle record needs for a positioning coefficient `M`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RecordBits {
    /// The positioning coefficient `M` of (17).
    pub m: f64,
    /// Formula (18): magnitude bits of one component, `ceil(log2 M)`.
    pub magnitude_bits: u32,
    /// Largest `|component|` of an offset between snapped lattice points
    /// of an edge no longer than `Lmax`, LSB steps: `floor(M) + 1`.
    pub component_max_lsb: u64,
    /// Two's-complement bits for `[-component_max_lsb, component_max_lsb]`.
    pub signed_component_bits: u32,
    /// Strip-control bits per record ([`STRIP_CONTROL_BITS`]).
    pub strip_control_bits: u32,
    /// The article's count: `3 * magnitude_bits + strip_control_bits`.
    pub article_count_bits: u32,
    /// What a record really needs: `3 * signed_component_bits + strip_control_bits`.
    pub needed_bits: u32,
    /// Whether the article's 16-bit record holds `needed_bits`.
    pub fits_article_record: bool,
    /// The largest integer `M` whose record fits 16 bits.
    pub largest_m_for_article_record: u32,
}

impl RecordBits {
    /// The record budget for positioning coefficient `m` (`m >= 1`).
    pub fn for_m(m: f64) -> RecordBits {
        let component_max_lsb = m.floor() as u64 + 1;
        let signed_component_bits = signed_bits(component_max_lsb);
        let magnitude_bits = ceil_log2(m);
        let needed_bits = 3 * signed_component_bits + STRIP_CONTROL_BITS;
        RecordBits {
            m,
            magnitude_bits,
            component_max_lsb,
            signed_component_bits,
            strip_control_bits: STRIP_CONTROL_BITS,
            article_count_bits: 3 * magnitude_bits + STRIP_CONTROL_BITS,
            needed_bits,
            fits_article_record: needed_bits <= ARTICLE_RECORD_BITS,
            largest_m_for_article_record: largest_m_for_bits(ARTICLE_RECORD_BITS),
        }
    }

    /// One plain sentence: can a 16-bit record hold a signed 3-D offset
    /// plus strip control at this `M`?
    pub fn verdict(&self) -> String {
        let yes_no = if self.fits_article_record {
            "Yes"
        } else {
            "No"
        };
        format!(
            "{yes_no}: at M = {} an offset component spans +-{} LSB after snapping, \
             which takes {} signed bits, so a record needs 3 x {} + {} (strip control) = {} bits; \
             the article's 16-bit record counted 3 x {} magnitude bits + 1 and holds a signed \
             offset only for M <= {}.",
            self.m,
            self.component_max_lsb,
            self.signed_component_bits,
            self.signed_component_bits,
            self.strip_control_bits,
            self.needed_bits,
            self.magnitude_bits,
            self.largest_m_for_article_record
        )
    }
}

/// Two's-complement bits that hold every integer in `[-k, k]`.
pub fn signed_bits(k: u64) -> u32 {
    ceil_log2(k as f64 + 1.0) + 1
}

/// The largest integer `M >= 1` whose record ([`RecordBits::needed_bits`])
/// fits in `record_bits` bits (0 when even `M = 1` does not fit).
pub fn largest_m_for_bits(record_bits: u32) -> u32 {
    if record_bits < STRIP_CONTROL_BITS {
        return 0;
    }
    let per_axis = (record_bits - STRIP_CONTROL_BITS) / 3;
    if per_axis < 2 {
        return 0;
    }
    // per_axis signed bits hold +-(2^(per_axis-1) - 1) = floor(M) + 1.
    let k = (1u64 << (per_axis - 1).min(62)) - 1;
    (k.saturating_sub(1)).min(u32::MAX as u64) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn article_m_needs_19_bits() {
        let r = RecordBits::for_m(25.0);
        assert_eq!(r.magnitude_bits, 5);
        assert_eq!(r.component_max_lsb, 26);
        assert_eq!(r.signed_component_bits, 6);
        assert_eq!(r.article_count_bits, 16);
        assert_eq!(r.needed_bits, 19);
        assert!(!r.fits_article_record);
        assert_eq!(r.largest_m_for_article_record, 14);
        assert!(r.verdict().starts_with("No:"));
    }

    #[test]
    fn small_m_fits_16_bits() {
        let r = RecordBits::for_m(14.0);
        assert_eq!(
            (r.component_max_lsb, r.signed_component_bits, r.needed_bits),
            (15, 5, 16)
        );
        assert!(r.fits_article_record);
        assert!(r.verdict().starts_with("Yes:"));
        assert!(!RecordBits::for_m(15.0).fits_article_record);
    }

    #[test]
    fn signed_bits_hand_values() {
        assert_eq!(signed_bits(0), 1);
        assert_eq!(signed_bits(1), 2); // -1..=1 in -2..=1
        assert_eq!(signed_bits(15), 5); // -16..=15
        assert_eq!(signed_bits(16), 6);
        assert_eq!(signed_bits(26), 6);
    }

    #[test]
    fn largest_m_agrees_with_for_m() {
        for bits in 4..=40 {
            let m = largest_m_for_bits(bits);
            if m >= 1 {
                assert!(RecordBits::for_m(m as f64).needed_bits <= bits, "{bits}");
            }
            assert!(
                RecordBits::for_m(m as f64 + 1.0).needed_bits > bits,
                "{bits}"
            );
        }
    }
}
