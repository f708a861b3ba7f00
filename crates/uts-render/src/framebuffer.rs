//! The shared frame buffer: one `u64` word per ray holding a depth key and a
//! payload, updated with an atomic minimum (stage 4, formula (12), with the
//! depth test the article leaves open: keep the nearest `t`).
//!
//! Word layout: `depth_key (40 bits) << 24 | normal_code (24 bits)`. The empty
//! word is `u64::MAX`. Because the depth key sits in the high bits, the
//! minimum word is the nearest hit; equal depths are broken by the normal
//! code, so the result does not depend on the order in which threads write:
//! the output is deterministic.
//!
//! The depth key encodes `t^2` (squared distance from the eye in lattice
//! units, times `2^(2 DEPTH_FRAC_BITS)`) as an integer "float": 7 exponent bits
//! (position of the leading one) and 33 mantissa bits below it, built with a
//! leading-zero count and a shift only. The key is monotonic in `t`, relative
//! precision `2^-33` in `t^2` (`2^-34` in `t`), for any `t^2 < 2^128`.

use std::sync::atomic::{AtomicU64, Ordering};

/// Fraction bits of the fixed-point distances whose squares are encoded.
pub const DEPTH_FRAC_BITS: u32 = 8;
/// The word of a ray that no triangle met.
pub const EMPTY: u64 = u64::MAX;
const MANT_BITS: u32 = 33;
const PAYLOAD_BITS: u32 = 24;

/// Depth key (40 bits) of an integer squared distance `t2` (units:
/// `(lattice LSB / 2^DEPTH_FRAC_BITS)^2`).
#[inline]
pub fn depth_key(t2: u128) -> u64 {
    if t2 == 0 {
        return 0;
    }
    let e = 127 - t2.leading_zeros(); // index of the leading one, 0..=127
    let mant = if e >= MANT_BITS {
        (t2 >> (e - MANT_BITS)) as u64
    } else {
        (t2 << (MANT_BITS - e)) as u64
    } & ((1u64 << MANT_BITS) - 1);
    ((e as u64) << MANT_BITS) | mant
}

/// [`depth_key`] of an integer squared distance below `2^64`, in `u64`
/// arithmetic (the same key).
#[inline]
pub fn depth_key_u64(t2: u64) -> u64 {
    if t2 == 0 {
        return 0;
    }
    let e = 63 - t2.leading_zeros(); // index of the leading one, 0..=63
    let mant = if e >= MANT_BITS {
        t2 >> (e - MANT_BITS)
    } else {
        t2 << (MANT_BITS - e)
    } & ((1u64 << MANT_BITS) - 1);
    ((e as u64) << MANT_BITS) | mant
}

/// [`depth_key_u64`] without branches (both shifts made, one kept), so
/// that a loop over many keys is vectorized (triangle_pass.rs); the same
/// key (property-tested).
#[inline(always)]
pub fn depth_key_u64_flat(t2: u64) -> u64 {
    let e = 63 - (t2 | 1).leading_zeros(); // index of the leading one
    let down = t2.wrapping_shr(e.wrapping_sub(MANT_BITS));
    let up = t2.wrapping_shl(MANT_BITS.wrapping_sub(e));
    let mant = if e >= MANT_BITS { down } else { up } & ((1u64 << MANT_BITS) - 1);
    let key = ((e as u64) << MANT_BITS) | mant;
    if t2 == 0 {
        0
    } else {
        key
    }
}

/// The depth key of `|r|^2` for a vertex's `r` (see
/// [`crate::transform::t2`]): in `u64` when every `|r_i| < 2^31` (the sum
/// of squares is then below `3 2^62`), else in `u128`; the same key.
#[inline]
pub fn depth_key_of(r: &[i64; 3]) -> u64 {
    let b = r[0].unsigned_abs() | r[1].unsigned_abs() | r[2].unsigned_abs();
    if b < 1 << 31 {
        let s = |x: i64| (x * x) as u64;
        depth_key_u64(s(r[0]) + s(r[1]) + s(r[2]))
    } else {
        depth_key(crate::transform::t2(r))
    }
}

/// Squared distance back from a depth key (lower end of its bucket), same
/// units as [`depth_key`]'s input, as `f64`.
pub fn depth_t2(key: u64) -> f64 {
    let e = (key >> MANT_BITS) as i32;
    let mant = (key & ((1u64 << MANT_BITS) - 1)) as f64 / (1u64 << MANT_BITS) as f64;
    (1.0 + mant) * 2f64.powi(e)
}

/// Depth key of a floating-point distance in lattice units (for the
/// `exact` and `reference` methods, which compute `t` in `f64`).
#[inline]
pub fn depth_key_f64(t_lsb: f64) -> u64 {
    let s = t_lsb * (1u64 << DEPTH_FRAC_BITS) as f64;
    depth_key((s * s) as u128)
}

/// Packs a depth key and a 24-bit payload into one word.
#[inline]
pub fn pack(key: u64, payload: u32) -> u64 {
    (key << PAYLOAD_BITS) | (payload as u64 & ((1 << PAYLOAD_BITS) - 1))
}

/// Splits a non-empty word into `(depth key, payload)`.
pub fn unpack(word: u64) -> (u64, u32) {
    (
        word >> PAYLOAD_BITS,
        (word & ((1 << PAYLOAD_BITS) - 1)) as u32,
    )
}

/// A grid of words, one per ray, shared by all threads.
pub struct FrameBuffer {
    width: u32,
    height: u32,
    words: Vec<AtomicU64>,
}

impl FrameBuffer {
    /// An empty buffer of `width x height` rays.
    pub fn new(width: u32, height: u32) -> FrameBuffer {
        let n = width as usize * height as usize;
        FrameBuffer {
            width,
            height,
            words: (0..n).map(|_| AtomicU64::new(EMPTY)).collect(),
        }
    }

    /// Ray columns.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Ray rows.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Keeps the smaller of the stored word and `word` at ray `(col, row)`,
    /// which must be inside the grid.
    #[inline]
    pub fn write_min(&self, col: u32, row: u32, word: u64) {
        let i = row as usize * self.width as usize + col as usize;
        // Cheap pre-check: most writes on a deep scene lose.
        let slot = &self.words[i];
        if slot.load(Ordering::Relaxed) > word {
            slot.fetch_min(word, Ordering::Relaxed);
        }
    }

    /// [`FrameBuffer::write_min`] of `pack(key, payload())`, calling
    /// `payload` only when the word can win: a stored word at or below
    /// `key << 24` (a nearer hit, or the same depth with payload 0) beats
    /// every word with this key. The same stored words as the eager form.
    #[inline(always)]
    pub fn write_min_lazy(&self, col: u32, row: u32, key: u64, payload: impl FnOnce() -> u32) {
        let i = row as usize * self.width as usize + col as usize;
        let slot = &self.words[i];
        if slot.load(Ordering::Relaxed) <= pack(key, 0) {
            return;
        }
        let word = pack(key, payload());
        if slot.load(Ordering::Relaxed) > word {
            slot.fetch_min(word, Ordering::Relaxed);
        }
    }

    /// Asks the CPU to bring the word of ray `(col, row)` into its cache
    /// (x86-64: a prefetch instruction; elsewhere nothing): the fast path
    /// issues one per hit of a pass before its writes, whose atomic
    /// minimum would otherwise keep the next hit's load from starting
    /// early. Changes no word. Out of range: nothing.
    #[inline(always)]
    pub fn prefetch(&self, col: u32, row: u32) {
        let i = row as usize * self.width as usize + col as usize;
        #[cfg(target_arch = "x86_64")]
        if let Some(w) = self.words.get(i) {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            // SAFETY: a prefetch reads nothing architecturally and cannot
            // fault; the address is that of an element of `words`.
            unsafe { _mm_prefetch::<_MM_HINT_T0>((w as *const AtomicU64).cast()) };
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = i;
    }

    /// The stored words, row-major.
    pub fn words(&self) -> Vec<u64> {
        self.words
            .iter()
            .map(|w| w.load(Ordering::Relaxed))
            .collect()
    }

    /// Bytes the buffer holds.
    pub fn bytes(&self) -> usize {
        self.words.len() * 8
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn depth_key_is_monotonic(a in 0u128..u128::MAX / 2, d in 0u128..1u128 << 100) {
            let b = a.saturating_add(d);
            prop_assert!(depth_key(a) <= depth_key(b));
            prop_assert!(depth_key(a) < 1u64 << 40);
        }

        #[test]
        fn u64_keys_equal_u128_keys(x in any::<u64>(), sh in 0u32..64) {
            let x = x >> sh;
            prop_assert_eq!(depth_key_u64(x), depth_key(x as u128));
        }

        #[test]
        fn flat_keys_equal_the_keys(x in any::<u64>(), sh in 0u32..64) {
            let x = x >> sh;
            prop_assert_eq!(depth_key_u64_flat(x), depth_key_u64(x));
        }

        #[test]
        fn keys_of_offsets_equal_keys_of_their_squares(r in proptest::array::uniform3(any::<i64>()), sh in proptest::array::uniform3(0u32..64)) {
            // Offsets of every size, so both branches of `depth_key_of` run
            // (|r_i| < 2^62 keeps the u128 sum of squares from overflowing).
            let r = [0, 1, 2].map(|a| (r[a] >> 2) >> sh[a]);
            prop_assert_eq!(depth_key_of(&r), depth_key(crate::transform::t2(&r)));
        }

        #[test]
        fn lazy_writes_keep_the_same_words(w in proptest::collection::vec((0u32..4, 0u64..8, 0u32..4), 0..64)) {
            let (eager, lazy) = (FrameBuffer::new(4, 1), FrameBuffer::new(4, 1));
            for &(col, key, payload) in &w {
                eager.write_min(col, 0, pack(key, payload));
                lazy.write_min_lazy(col, 0, key, || payload);
            }
            prop_assert_eq!(eager.words(), lazy.words());
        }

        #[test]
        fn depth_key_roundtrips_to_relative_precision(t2 in 1u128..u128::MAX) {
            let back = depth_t2(depth_key(t2));
            let rel = (back - t2 as f64).abs() / t2 as f64;
            prop_assert!(rel < 2e-10, "relative error {rel}");
        }
    }

    #[test]
    fn nearest_word_wins_whatever_the_order() {
        let fb = FrameBuffer::new(2, 1);
        let near = pack(depth_key(100), 7);
        let far = pack(depth_key(101), 3);
        fb.write_min(0, 0, far);
        fb.write_min(0, 0, near);
        fb.write_min(1, 0, near);
        fb.write_min(1, 0, far);
        assert_eq!(fb.words(), vec![near, near]);
        assert_eq!(unpack(near), (depth_key(100), 7));
    }
}
