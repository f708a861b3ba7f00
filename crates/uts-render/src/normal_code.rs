//! The frame buffer's 24-bit payload: a triangle's plane normal in
//! octahedral encoding (Meyer et al. 2010, "On floating-point normal
//! vectors"), 12 bits per coordinate, computed from the integer normal with
//! integer adds, one absolute value per axis and two exact divisions by
//! one `f64` reciprocal.
//!
//! The angle error of the code stays below 0.08 degrees (checked by a
//! property test), far below the faceting error of any mesh the renderer draws.

use glam::DVec3;

const BITS: u32 = 12;
const MAX: i64 = (1 << BITS) - 1;

/// Octahedral code of a non-zero integer vector `n` (components
/// `|n_i| < 2^40`, as triangle.rs guarantees). The zero vector gets the code of +z.
#[inline]
pub fn encode_i64(n: [i64; 3]) -> u32 {
    let l1 = n[0].abs() + n[1].abs() + n[2].abs();
    if l1 == 0 {
        return encode_i64([0, 0, 1]);
    }
    let (u, v) = if n[2] >= 0 {
        (n[0], n[1])
    } else {
        (
            (l1 - n[1].abs()) * n[0].signum_or_one(),
            (l1 - n[0].abs()) * n[1].signum_or_one(),
        )
    };
    // Map [-l1, l1] to [0, MAX] with rounding: (x + l1) * MAX / (2 l1).
    // |n_i| < 2^40 keeps (x + l1) MAX + l1 < 2^55: i64 suffices.
    // The two divisions share `2 l1`: one reciprocal, then [`div_floor`].
    let d = 2 * l1;
    let inv = 1.0 / d as f64;
    let q = |x: i64| div_floor((x + l1) * MAX + l1, d, inv) as u32;
    (q(u) << BITS) | q(v)
}

/// [`encode_i64`] of a vector with components `|n_i| < 2^31`, without
/// branches (so that a loop over many normals is vectorized: the SIMD
/// triangle pass, triangle_pass.rs); the same code (property-tested). The
/// zero vector gets a meaningless code (callers only use non-zero ones).
#[inline(always)]
pub fn encode_small(n: [i64; 3]) -> u32 {
    let a = [n[0].abs(), n[1].abs(), n[2].abs()];
    let l1 = a[0] + a[1] + a[2];
    let s = |x: i64| if x >= 0 { 1 } else { -1 };
    let neg = n[2] < 0;
    let u = if neg { (l1 - a[1]) * s(n[0]) } else { n[0] };
    let v = if neg { (l1 - a[0]) * s(n[1]) } else { n[1] };
    let d = 2 * l1;
    let inv = 1.0 / d as f64;
    let q = |x: i64| div_floor_nearest((x + l1) * MAX + l1, d, inv) as u32;
    (q(u) << BITS) | q(v)
}

/// [`div_floor`] with the estimate rounded to the nearest integer by
/// adding `1.5 2^52` (a vector instruction, where the saturating `as i64`
/// of Rust is not): it is the quotient or one more, and the remainder's
/// sign finds which; the same integer (property-tested). Wrapping
/// arithmetic: a zero `b` gives a meaningless result, no panic.
#[inline(always)]
fn div_floor_nearest(a: i64, b: i64, inv: f64) -> i64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    let x = a as f64 * inv;
    let q = ((x + MAGIC).to_bits() as i64).wrapping_sub(MAGIC.to_bits() as i64);
    let r = a.wrapping_sub(q.wrapping_mul(b));
    q + (r >= b) as i64 - (r < 0) as i64
}

/// `a / b` for `0 <= a < 2^56`, `0 < b` and a quotient below `2^20`, given
/// `inv = 1 / b` in `f64`: the estimate `a inv` is within `2^-30` of the
/// quotient (three roundings of relative size `2^-53`), so its truncation
/// is off by at most one, which one multiply finds. The same integer as
/// the integer division (property-tested), without its latency.
#[inline(always)]
fn div_floor(a: i64, b: i64, inv: f64) -> i64 {
    let q = (a as f64 * inv) as i64;
    let r = a - q * b;
    q + (r >= b) as i64 - (r < 0) as i64
}

/// Octahedral code of a floating-point vector (for the reference method).
pub fn encode_f64(n: DVec3) -> u32 {
    let m = n.abs().max_element();
    if m.is_nan() || m <= 0.0 || !m.is_finite() {
        return encode_i64([0, 0, 1]);
    }
    let s = (1u64 << 38) as f64 / m;
    encode_i64([(n.x * s) as i64, (n.y * s) as i64, (n.z * s) as i64])
}

/// The unit vector a code stands for.
pub fn decode(code: u32) -> DVec3 {
    let u = ((code >> BITS) as i64 & MAX) as f64 / MAX as f64 * 2.0 - 1.0;
    let v = (code as i64 & MAX) as f64 / MAX as f64 * 2.0 - 1.0;
    let z = 1.0 - u.abs() - v.abs();
    let (x, y) = if z >= 0.0 {
        (u, v)
    } else {
        ((1.0 - v.abs()) * sign1(u), (1.0 - u.abs()) * sign1(v))
    };
    DVec3::new(x, y, z).normalize()
}

fn sign1(x: f64) -> f64 {
    if x >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

trait SignumOrOne {
    fn signum_or_one(self) -> i64;
}

impl SignumOrOne for i64 {
    #[inline]
    fn signum_or_one(self) -> i64 {
        if self >= 0 {
            1
        } else {
            -1
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn code_roundtrips_within_0_08_degrees(
            x in -1000i64..1000, y in -1000i64..1000, z in -1000i64..1000
        ) {
            prop_assume!(x != 0 || y != 0 || z != 0);
            let n = DVec3::new(x as f64, y as f64, z as f64).normalize();
            let back = decode(encode_i64([x, y, z]));
            let angle_deg = n.dot(back).clamp(-1.0, 1.0).acos().to_degrees();
            prop_assert!(angle_deg < 0.08, "angle {angle_deg} deg for {n:?}");
            let back_f = decode(encode_f64(n));
            prop_assert!(n.dot(back_f).clamp(-1.0, 1.0).acos().to_degrees() < 0.08);
        }
    }

    proptest! {
        #[test]
        fn div_floor_is_the_integer_division(
            b in 1i64..1 << 43, q in 0i64..1 << 20, r in any::<u64>(), big in any::<bool>()
        ) {
            // Every quotient encode_i64 makes (numerators up to 2^55), and
            // numerators at the division's edges (r = 0, b - 1).
            let r = if big { (r % b as u64) as i64 } else { (r % 2) as i64 * (b - 1) };
            let a = (q * b + r).min((1 << 56) - 1);
            prop_assert_eq!(div_floor(a, b, 1.0 / b as f64), a / b);
            prop_assert_eq!(div_floor_nearest(a, b, 1.0 / b as f64), a / b);
        }

        #[test]
        fn codes_equal_the_integer_division_codes(n in proptest::array::uniform3(-(1i64 << 40) + 1..1 << 40)) {
            let l1 = n[0].abs() + n[1].abs() + n[2].abs();
            prop_assume!(l1 != 0);
            let (u, v) = if n[2] >= 0 {
                (n[0], n[1])
            } else {
                (
                    (l1 - n[1].abs()) * n[0].signum_or_one(),
                    (l1 - n[0].abs()) * n[1].signum_or_one(),
                )
            };
            let q = |x: i64| (((x + l1) * MAX + l1) / (2 * l1)) as u32;
            prop_assert_eq!(encode_i64(n), (q(u) << BITS) | q(v));
        }
    }

    proptest! {
        #[test]
        fn small_codes_equal_the_codes(n in proptest::array::uniform3(-(1i64 << 31) + 1..1 << 31), sh in proptest::array::uniform3(0u32..32)) {
            let n = [0, 1, 2].map(|a| n[a] >> sh[a]);
            prop_assume!(n != [0, 0, 0]);
            prop_assert_eq!(encode_small(n), encode_i64(n));
        }
    }

    #[test]
    fn axes_decode_exactly_enough() {
        for n in [
            [0, 0, 5],
            [0, 0, -5],
            [3, 0, 0],
            [-3, 0, 0],
            [0, 9, 0],
            [0, -9, 0],
        ] {
            let d = decode(encode_i64(n));
            let e = DVec3::new(n[0] as f64, n[1] as f64, n[2] as f64).normalize();
            assert!(d.dot(e) > 0.99999, "{n:?} -> {d:?}");
        }
    }
}
