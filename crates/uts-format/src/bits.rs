//! Bit writer and reader of block payloads.
//!
//! Bit order (normative, see format-spec §5): fields are packed
//! least-significant bit first; bit `i` of the payload is bit `i % 8` of
//! byte `i / 8`. A field of width `w` occupies payload bits `p .. p + w`, its
//! bit 0 at `p`. Signed fields are two's complement in `w` bits.

/// Appends fields of 0..=32 bits to a byte vector, LSB first.
#[derive(Debug, Default, Clone)]
pub struct BitWriter {
    bytes: Vec<u8>,
    /// The bits not yet in `bytes` (fewer than 32 between calls).
    acc: u64,
    acc_bits: u32,
}

impl BitWriter {
    /// An empty writer.
    pub fn new() -> BitWriter {
        BitWriter::default()
    }

    /// Appends the low `width` bits of `value` (`width <= 32`).
    #[inline]
    pub fn put(&mut self, value: u32, width: u32) {
        debug_assert!(width <= 32);
        let v = (value as u64) & ((1u64 << width) - 1);
        // Fewer than 32 bits held, at most 32 more: they fit the u64, and
        // whole 32-bit words go out at once (the split transport's join
        // rebuilds payloads field by field through here).
        self.acc |= v << self.acc_bits;
        self.acc_bits += width;
        if self.acc_bits >= 32 {
            self.bytes
                .extend_from_slice(&(self.acc as u32).to_le_bytes());
            self.acc >>= 32;
            self.acc_bits -= 32;
        }
    }

    /// Appends a signed value in `width` bits (two's complement).
    #[inline]
    pub fn put_signed(&mut self, value: i32, width: u32) {
        self.put(value as u32, width);
    }

    /// Number of bits written so far.
    pub fn bit_len(&self) -> u64 {
        self.bytes.len() as u64 * 8 + self.acc_bits as u64
    }

    /// The bytes, the last one padded with zero bits.
    pub fn finish(mut self) -> Vec<u8> {
        let n = self.acc_bits.div_ceil(8) as usize;
        self.bytes.extend_from_slice(&self.acc.to_le_bytes()[..n]);
        self.bytes
    }
}

/// Reading past the end of a payload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutOfBits {
    /// Bit position of the field that did not fit.
    pub bit: u64,
}

/// Reads fields of 0..=32 bits from a payload, LSB first.
///
/// The buffer given to [`BitReader::new`] must hold the payload followed by
/// at least 8 zero bytes of padding (see [`padded`]), so that every read is
/// one unaligned 64-bit load.
#[derive(Debug)]
pub struct BitReader<'a> {
    buf: &'a [u8],
    pos: u64,
    len_bits: u64,
}

/// Bytes of padding a [`BitReader`] buffer needs after the payload.
pub const PAD_BYTES: usize = 8;

/// Appends the padding a [`BitReader`] needs.
pub fn padded(mut payload: Vec<u8>) -> Vec<u8> {
    payload.extend_from_slice(&[0u8; PAD_BYTES]);
    payload
}

impl<'a> BitReader<'a> {
    /// A reader of the first `len_bytes` bytes of `buf`; `buf` must be at
    /// least `len_bytes + PAD_BYTES` long.
    ///
    /// # Panics
    /// If `buf` is shorter than `len_bytes + PAD_BYTES` (a caller bug, not
    /// an input problem).
    pub fn new(buf: &'a [u8], len_bytes: usize) -> BitReader<'a> {
        assert!(buf.len() >= len_bytes + PAD_BYTES, "unpadded bit buffer");
        BitReader {
            buf,
            pos: 0,
            len_bits: len_bytes as u64 * 8,
        }
    }

    /// Current bit position.
    #[inline]
    pub fn position(&self) -> u64 {
        self.pos
    }

    /// Bits left before the end of the payload.
    #[inline]
    pub fn remaining(&self) -> u64 {
        self.len_bits - self.pos
    }

    /// Reads an unsigned field of `width <= 32` bits.
    #[inline]
    pub fn get(&mut self, width: u32) -> Result<u32, OutOfBits> {
        if self.pos + width as u64 > self.len_bits {
            return Err(OutOfBits { bit: self.pos });
        }
        let byte = (self.pos >> 3) as usize;
        let shift = (self.pos & 7) as u32;
        let mut w = [0u8; 8];
        w.copy_from_slice(&self.buf[byte..byte + 8]);
        let word = u64::from_le_bytes(w) >> shift;
        self.pos += width as u64;
        let mask = if width == 32 {
            u32::MAX as u64
        } else {
            (1u64 << width) - 1
        };
        Ok((word & mask) as u32)
    }

    /// The next 32 bits without consuming them; bits past the end of the
    /// payload read as the buffer's zero padding (use [`BitReader::get`] to
    /// consume, which checks the end).
    #[inline]
    pub fn peek32(&self) -> u32 {
        let byte = ((self.pos >> 3) as usize).min(self.len_bits as usize / 8);
        let shift = (self.pos & 7) as u32;
        let mut w = [0u8; 8];
        w.copy_from_slice(&self.buf[byte..byte + 8]);
        (u64::from_le_bytes(w) >> shift) as u32
    }

    /// Reads a signed (two's complement) field of `1..=32` bits.
    #[inline]
    pub fn get_signed(&mut self, width: u32) -> Result<i32, OutOfBits> {
        let v = self.get(width)?;
        if width == 0 {
            return Ok(0);
        }
        let s = 32 - width;
        Ok(((v << s) as i32) >> s)
    }
}

/// Number of bits needed to write `v` unsigned (0 for 0).
#[inline]
pub fn bit_length(v: u64) -> u32 {
    64 - v.leading_zeros()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn fields_roundtrip(fields in proptest::collection::vec((any::<u32>(), 0u32..=32), 0..200)) {
            let mut w = BitWriter::new();
            for &(v, n) in &fields {
                w.put(v, n);
            }
            let bits = w.bit_len();
            let bytes = w.finish();
            prop_assert_eq!(bytes.len() as u64, bits.div_ceil(8));
            let len = bytes.len();
            let buf = padded(bytes);
            let mut r = BitReader::new(&buf, len);
            for &(v, n) in &fields {
                let mask = if n == 32 { u32::MAX } else { (1u32 << n) - 1 };
                prop_assert_eq!(r.get(n).unwrap(), v & mask);
            }
            prop_assert!(r.remaining() < 8);
        }

        #[test]
        fn signed_roundtrip(v in -(1i32 << 15)..(1i32 << 15), n in 17u32..=32) {
            let mut w = BitWriter::new();
            w.put_signed(v, n);
            let bytes = w.finish();
            let len = bytes.len();
            let buf = padded(bytes);
            prop_assert_eq!(BitReader::new(&buf, len).get_signed(n).unwrap(), v);
        }
    }

    #[test]
    fn reading_past_the_end_is_an_error() {
        let buf = padded(vec![0xFF]);
        let mut r = BitReader::new(&buf, 1);
        assert_eq!(r.get(5), Ok(31));
        assert_eq!(r.get(4), Err(OutOfBits { bit: 5 }));
        assert_eq!(r.get(3), Ok(7));
    }
}
