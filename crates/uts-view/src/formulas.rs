//! Formulas (1) and (15)-(20) of `method.md` (the article's §2, §4 and §5),
//! plus the Sierpinski subdivision count of §7 used by Table 2.
//!
//! Every function is a plain `f64` function with its unit in its name and
//! argument names: `_m` metres, `_m2` square metres, `_rad` radians, `_s`
//! seconds, `_bits`, `_bytes`. None of them validates its arguments; a
//! [`ViewProfile`](crate::ViewProfile) is validated once when it is built.

/// Relative tolerance used where a ratio that is a power of two in exact
/// arithmetic (e.g. `Lmax / dl = 32`) comes out a few ULP above it.
const POW2_REL_TOL: f64 = 1e-9;

/// `ceil(log2(x))` for `x > 0`, robust to rounding noise: a value within
/// a relative `1e-9` above a power of two counts as that power. Values
/// `<= 1` give 0 (no bits are needed to tell apart one value).
pub fn ceil_log2(x: f64) -> u32 {
    if x.is_nan() || x <= 1.0 + POW2_REL_TOL {
        return 0;
    }
    if x.is_infinite() {
        return u32::MAX;
    }
    let mut k = x.log2().ceil().max(0.0) as u32;
    // Fix the estimate so that 2^(k-1) < x / (1 + tol) <= 2^k.
    while k > 0 && 2f64.powi(k as i32 - 1) * (1.0 + POW2_REL_TOL) >= x {
        k -= 1;
    }
    while 2f64.powi(k as i32) * (1.0 + POW2_REL_TOL) < x {
        k += 1;
    }
    k
}

/// Linear size of one ray spacing (a "pixel") at distance `d_m` for an
/// angular spacing `alpha_rad`: `2 d tan(alpha / 2)`, metres.
///
/// This is the right-hand side of condition (1) with `Dmin = d`.
pub fn pixel_size_m(d_m: f64, alpha_rad: f64) -> f64 {
    2.0 * d_m * (0.5 * alpha_rad).tan()
}

/// Condition (1): the longest edge allowed in an ultimate triangulated
/// surface seen from `dmin_m` or further, `Lmax = 2 Dmin tan(alpha / 2)`,
/// metres.
///
/// Example: `Dmin = 2 m`, `alpha = 1/1024 rad` give `Lmax = 1.953 mm`.
pub fn lmax_m(dmin_m: f64, alpha_rad: f64) -> f64 {
    pixel_size_m(dmin_m, alpha_rad)
}

/// Formula (15): the distance at which an object of largest linear size
/// `l_ts_m` just fits the smallest view angle `beta_rad` of the screen,
/// `Dmin = l_TS / (2 tan(beta / 2))`, metres.
pub fn dmin_fit_m(l_ts_m: f64, beta_rad: f64) -> f64 {
    l_ts_m / (2.0 * (0.5 * beta_rad).tan())
}

/// Formula (17): the weight of the least significant bit of a coordinate,
/// `dl = 2 Dmin tan(alpha / 2) / M = Lmax / M`, metres.
///
/// `lmax_m` is the edge bound of (1); `m` is the positioning coefficient
/// `M` (the article's 25: an edge is placed with a step of `Lmax / 25`).
pub fn dl_m(lmax_m: f64, m: f64) -> f64 {
    lmax_m / m
}

/// Formula (16): bits of one vertex coordinate in the object's coordinate
/// system, `n_vertex = ceil(log2(l_TS / dl))`, as the article writes it.
///
/// Note: a coordinate spanning `l_TS` on a lattice of step `dl` takes
/// `floor(l_TS / dl) + 1` values, which can need one bit more than (16)
/// when `l_TS / dl` is a power of two; [`lattice_bits`] counts that exactly.
pub fn n_vertex_bits(l_ts_m: f64, dl_m: f64) -> u32 {
    ceil_log2(l_ts_m / dl_m)
}

/// Formula (18): bits of the magnitude of one offset component,
/// `n_offset = ceil(log2(Lmax / dl)) = ceil(log2 M)`.
///
/// This is a magnitude: a signed component needs one bit more, see
/// [`RecordBits`](crate::RecordBits).
pub fn n_offset_bits(lmax_m: f64, dl_m: f64) -> u32 {
    ceil_log2(lmax_m / dl_m)
}

/// Bits of an unsigned integer that takes every lattice value from `0` to
/// `floor(extent_m / dl_m)`: `ceil(log2(floor(extent / dl) + 1))`.
pub fn lattice_bits(extent_m: f64, dl_m: f64) -> u32 {
    let steps = (extent_m / dl_m).floor();
    ceil_log2(steps + 1.0)
}

/// Area of an equilateral triangle with edge `edge_m`, `(sqrt 3 / 4) L^2`,
/// square metres (`S_t` of (19)).
pub fn equilateral_area_m2(edge_m: f64) -> f64 {
    0.25 * 3f64.sqrt() * edge_m * edge_m
}

/// Formula (19): triangles of an ultimate surface of area `area_m2` made of
/// equilateral triangles of edge `lmax_m`, `N_t = S / S_t`.
///
/// This is the ideal (smallest) count: real subdivisions have shorter,
/// unequal edges and so more triangles.
pub fn ideal_triangle_count(area_m2: f64, lmax_m: f64) -> f64 {
    area_m2 / equilateral_area_m2(lmax_m)
}

/// Formula (20): bus bandwidth needed to send `n_triangles` records of
/// `bytes_per_triangle` each within one frame of `frame_s` seconds,
/// `B = N_t * VT / T_frame`, bytes per second.
pub fn bandwidth_bytes_per_s(n_triangles: f64, bytes_per_triangle: f64, frame_s: f64) -> f64 {
    n_triangles * bytes_per_triangle / frame_s
}

/// Formula (20) solved for `N_t`: triangles a bus of `bus_bytes_per_s`
/// carries in one frame of `frame_s` seconds at `bytes_per_triangle` each
/// (the `N_t` column of Table 1).
pub fn triangles_per_frame(bus_bytes_per_s: f64, bytes_per_triangle: f64, frame_s: f64) -> f64 {
    bus_bytes_per_s * frame_s / bytes_per_triangle
}

/// Sierpinski levels that condition (13) needs at distance `d_m` with
/// supersampling degree `n_sub`, for a surface made ultimate for `dmin_m`.
///
/// Derivation. The surface's edges are at most `Lmax = 2 Dmin tan(a/2)`
/// (condition (1)). With `n_sub` sub-samples per pixel the sub-pixel is
/// `1 / sqrt(n_sub)` of the pixel in each direction, so at distance `D` its
/// linear size is `l(D) = 2 D tan(a/2) / sqrt(n_sub)`. One Sierpinski level
/// halves every edge (and multiplies the triangle count by 4), so after `k`
/// levels edges are at most `Lmax / 2^k`. Condition (13) stops when the
/// edge is no longer than the sub-pixel: `Lmax / 2^k <= l(D)`, i.e.
/// `2^k >= sqrt(n_sub) * Dmin / D` (the `tan` cancels). The answer is the
/// smallest such `k >= 0`: `k = max(0, ceil(log2(sqrt(n_sub) Dmin / D)))`.
/// (13) tests the nearest vertex of each triangle; this uses the object's
/// distance `D` for all of them, as Table 2 does.
///
/// Examples: `Dmin = D`, `n_sub = 4` gives 1 level; `Dmin = 2`, `D = 5`,
/// `n_sub = 4` gives 0 (the sub-pixel at 5 m is 1.25 pixels at 2 m).
pub fn sierpinski_levels(dmin_m: f64, d_m: f64, n_sub: u32) -> u32 {
    ceil_log2((n_sub as f64).sqrt() * dmin_m / d_m)
}

/// Triangles after `levels` Sierpinski levels on `n_triangles`:
/// `N_t^max = N_t * 4^levels`.
pub fn sierpinski_triangle_count(n_triangles: f64, levels: u32) -> f64 {
    n_triangles * 4f64.powi(levels as i32)
}

/// The continuous lower bound of [`sierpinski_triangle_count`]: the
/// triangles of an ideal surface whose edges exactly match the sub-pixel at
/// `d_m`, `N_t * max(1, n_sub * (Dmin / D)^2)` (the base surface is never
/// coarsened, hence the `max`).
pub fn continuous_subdivided_count(n_triangles: f64, dmin_m: f64, d_m: f64, n_sub: u32) -> f64 {
    let r = dmin_m / d_m;
    n_triangles * (n_sub as f64 * r * r).max(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(f64::MIN_POSITIVE)
    }

    #[test]
    fn ceil_log2_hand_values() {
        assert_eq!(ceil_log2(0.5), 0);
        assert_eq!(ceil_log2(1.0), 0);
        assert_eq!(ceil_log2(1.5), 1);
        assert_eq!(ceil_log2(2.0), 1);
        assert_eq!(ceil_log2(2.000_000_000_1), 1);
        assert_eq!(ceil_log2(2.001), 2);
        assert_eq!(ceil_log2(25.0), 5);
        assert_eq!(ceil_log2(32.0), 5);
        assert_eq!(ceil_log2(33.0), 6);
        assert_eq!(ceil_log2(20_153.68), 15);
        assert_eq!(ceil_log2(f64::NAN), 0);
    }

    #[test]
    fn condition_1_for_the_article_example() {
        // 2 * 2 m * tan(1/2048) = 4 * 4.882812888e-4 = 1.953125155e-3 m.
        let l = lmax_m(2.0, 1.0 / 1024.0);
        assert!(close(l, 1.953_125_155e-3, 1e-9), "{l}");
        // Aircraft: ten times the distance, ten times the edge.
        assert!(close(lmax_m(20.0, 1.0 / 1024.0), 10.0 * l, 1e-12));
    }

    #[test]
    fn formula_15_fits_the_screen() {
        // tan(0.375) = 0.393627, so 1.8 m fits at 1.8 / 0.787253 = 2.28643 m.
        let d = dmin_fit_m(1.8, 0.75);
        assert!(close(d, 2.286_43, 1e-5), "{d}");
        // Back-substitution: the object spans exactly beta at that distance.
        assert!(close(2.0 * (0.5 * 1.8 / d).atan(), 0.75, 1e-12));
    }

    #[test]
    fn formulas_16_17_18_give_the_article_bits() {
        // At the limit of (15) l_TS = 2 Dmin tan(beta/2), so
        // l_TS / dl = M tan(beta/2) / tan(alpha/2) = 25 * 0.393627 / 4.8828e-4 = 20153.7.
        let dmin = 2.0;
        let l_ts = 2.0 * dmin * (0.375f64).tan();
        let lmax = lmax_m(dmin, 1.0 / 1024.0);
        let dl = dl_m(lmax, 25.0);
        assert!(close(dl, 7.8125e-5, 1e-6), "{dl}");
        assert!(close(l_ts / dl, 20_153.68, 1e-6), "{}", l_ts / dl);
        assert_eq!(n_vertex_bits(l_ts, dl), 15);
        assert_eq!(n_offset_bits(lmax, dl), 5);
        assert_eq!(n_offset_bits(lmax, dl_m(lmax, 32.0)), 5);
        assert_eq!(n_offset_bits(lmax, dl_m(lmax, 33.0)), 6);
    }

    #[test]
    fn lattice_bits_count_both_ends() {
        // 0..=32 is 33 values: 6 bits, while (16) says log2(32) = 5.
        assert_eq!(lattice_bits(32.0, 1.0), 6);
        assert_eq!(n_vertex_bits(32.0, 1.0), 5);
        assert_eq!(lattice_bits(31.5, 1.0), 5);
        assert_eq!(lattice_bits(0.0, 1.0), 0);
    }

    #[test]
    fn formula_19_for_table_2() {
        // S_t = 0.4330127 * (1.953125155e-3)^2 = 1.651813e-6 m^2; 1.8 / S_t = 1.089712e6.
        let n = ideal_triangle_count(1.8, lmax_m(2.0, 1.0 / 1024.0));
        assert!(close(n, 1.089_712e6, 1e-6), "{n}");
        let n = ideal_triangle_count(700.0, lmax_m(20.0, 1.0 / 1024.0));
        assert!(close(n, 4.237_769e6, 1e-6), "{n}");
        assert!(close(equilateral_area_m2(2.0), 3f64.sqrt(), 1e-15));
    }

    #[test]
    fn formula_20_for_tables_1_and_2() {
        // Table 1 row 1: 2000e6 B/s * 0.033 s / 2 B = 3.3e7 triangles.
        assert!(close(triangles_per_frame(2000e6, 2.0, 0.033), 3.3e7, 1e-12));
        // Table 2, human: 1.1e6 * 4 B / 0.033 s = 133.33e6 B/s = 127.157 MiB/s.
        let b = bandwidth_bytes_per_s(1.1e6, 4.0, 0.033) / 1_048_576.0;
        assert!(close(b, 127.157, 1e-5), "{b}");
    }

    #[test]
    fn sierpinski_levels_for_table_2() {
        assert_eq!(sierpinski_levels(2.0, 2.0, 1), 0);
        assert_eq!(sierpinski_levels(2.0, 2.0, 4), 1);
        assert_eq!(sierpinski_levels(2.0, 5.0, 4), 0);
        assert_eq!(sierpinski_levels(20.0, 20.0, 4), 1);
        assert_eq!(sierpinski_levels(20.0, 45.0, 4), 0);
        assert_eq!(sierpinski_levels(20.0, 90.0, 16), 0);
        assert_eq!(sierpinski_levels(20.0, 20.0, 16), 2);
        assert_eq!(sierpinski_levels(20.0, 10.0, 1), 1);
        assert_eq!(sierpinski_triangle_count(4.2e6, 1), 16.8e6);
        assert!(close(
            continuous_subdivided_count(1.0, 2.0, 5.0, 4),
            1.0,
            0.0
        ));
        assert!(close(
            continuous_subdivided_count(1.0, 2.0, 2.0, 4),
            4.0,
            1e-15
        ));
    }

    proptest! {
        #[test]
        fn ceil_log2_brackets_its_argument(x in 1.01f64..1e15) {
            let k = ceil_log2(x);
            prop_assert!(2f64.powi(k as i32) >= x * (1.0 - 1e-9));
            prop_assert!(k == 0 || 2f64.powi(k as i32 - 1) < x);
        }

        #[test]
        fn sierpinski_levels_satisfy_condition_13(
            dmin in 0.01f64..100.0, d in 0.01f64..1000.0, sub_exp in 0u32..5
        ) {
            let n_sub = 4u32.pow(sub_exp);
            let k = sierpinski_levels(dmin, d, n_sub);
            let alpha = 1.0 / 1024.0;
            let sub_px = pixel_size_m(d, alpha) / (n_sub as f64).sqrt();
            let edge = lmax_m(dmin, alpha) / 2f64.powi(k as i32);
            // k levels are enough ...
            prop_assert!(edge <= sub_px * (1.0 + 1e-9));
            // ... and one fewer is not.
            prop_assert!(k == 0 || 2.0 * edge > sub_px);
            // The discrete count is at least the continuous bound, at most 4x it.
            let disc = sierpinski_triangle_count(1.0, k);
            let cont = continuous_subdivided_count(1.0, dmin, d, n_sub);
            prop_assert!(disc >= cont * (1.0 - 1e-9) && disc <= 4.0 * cont * (1.0 + 1e-9));
        }

        #[test]
        fn lmax_and_dmin_fit_are_linear_in_distance(d in 0.001f64..1e4, a in 1e-5f64..0.1) {
            prop_assert!(close(lmax_m(2.0 * d, a), 2.0 * lmax_m(d, a), 1e-12));
            // An object of size Lmax fits the "screen" of angle alpha at Dmin.
            prop_assert!(close(dmin_fit_m(lmax_m(d, a), a), d, 1e-9));
        }
    }
}
