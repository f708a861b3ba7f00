//! Circular-arc point-normal interpolation: reproduces circles and spheres
//! exactly from point-normal pairs (the "plane normals of neighbours
//! converge" behaviour that method.md §3 asks for).
//!
//! **Edge curve.** For an edge `P0 → P1` with chord `c` (length `L`, unit
//! `ĉ`) and normals `N0`, `N1`, each endpoint's tangent makes the angle
//! `theta_i` with the chord, `sin theta0 = -ĉ·N0`, `sin theta1 = ĉ·N1`
//! (positive where the surface bulges to the side the normals face). A
//! circular arc makes equal angles at both ends, so uts uses the arc with
//! `theta = (theta0 + theta1) / 2`, lying in the plane spanned by `ĉ` and
//! the bulge direction `h` (the part of `N0 + N1` normal to the chord).
//! With `psi = theta (2t - 1)` the point at parameter `t` is
//! `M + ĉ L/2 · sin psi / sin theta + h L/2 · (cos psi - cos theta) / sin theta`,
//! `M` the chord midpoint: uniform in arc angle, so equal parameter steps
//! give equal chords. Two points on a circle with its normals give exactly
//! that circle; the formula is symmetric in the two endpoints. The normal
//! along the arc rotates with it (plus a linear share of the endpoints'
//! out-of-plane parts), so arcs can be chained.
//!
//! **Interior.** Nielson's side-vertex construction: for each corner `k`,
//! the point at the projection of `b` onto the opposite edge is taken on
//! that edge's arc (with its arc normal), and a second arc from there to
//! corner `k` is evaluated at `b_k`. The three results are averaged. On a
//! sphere with exact normals every arc is a great-circle arc, so each of
//! the three points lies on the sphere and their mean is within a tiny
//! fraction of the edge length of it.
//!
//! **Limits.** An inflection (normals that tilt the same way, an S-shaped
//! edge) has `theta0 ≈ -theta1` and gives a nearly straight edge: a circle
//! cannot turn twice. `|theta|` is capped at [`MAX_THETA_RAD`] (a
//! half-circle and a little), so flipped normals cannot throw a point
//! further than about `0.7 L` from the chord.

use glam::DVec3;

/// Largest half-angle of an edge arc, radians (a little under 90°): keeps
/// the bulge of an edge below its length even for contradictory normals.
pub const MAX_THETA_RAD: f64 = 1.4;

/// An evaluated arc point and the unit normal there.
#[derive(Clone, Copy, Debug)]
pub struct ArcPoint {
    /// Position, metres.
    pub p: DVec3,
    /// Unit normal.
    pub n: DVec3,
}

/// The part of an arc that does not depend on the parameter (two `asin`,
/// the bulge plane, the endpoints' normal residuals): built once per edge
/// of a triangle, then evaluated at many parameters with [`Arc::at`]
/// (bitwise the values [`arc`] gives: the same operations in the same
/// order).
#[derive(Clone, Copy, Debug)]
pub struct Arc {
    p0: DVec3,
    c: DVec3,
    n0: DVec3,
    n1: DVec3,
    /// `None`: a straight segment (degenerate chord or no bulge).
    curve: Option<Curve>,
}

#[derive(Clone, Copy, Debug)]
struct Curve {
    ch: DVec3,
    h: DVec3,
    mid: DVec3,
    theta: f64,
    /// `cos theta`.
    ct: f64,
    /// `L / (2 sin theta)`: the scale of the arc's unit-circle coordinates.
    scale: f64,
    r0: DVec3,
    r1: DVec3,
}

impl Arc {
    /// The arc from `(p0, n0)` to `(p1, n1)` (always inlined: where only
    /// the point of [`Arc::at`] is used, the normal's residuals vanish).
    #[inline(always)]
    pub fn new(p0: DVec3, n0: DVec3, p1: DVec3, n1: DVec3) -> Self {
        let c = p1 - p0;
        let len = c.length();
        let straight = Arc {
            p0,
            c,
            n0,
            n1,
            curve: None,
        };
        if len <= 0.0 || !len.is_finite() {
            return straight;
        }
        let ch = c * (1.0 / len);
        let s0 = (-ch.dot(n0)).clamp(-1.0, 1.0);
        let s1 = ch.dot(n1).clamp(-1.0, 1.0);
        let theta = (0.5 * asin_sum(s0, s1)).clamp(-MAX_THETA_RAD, MAX_THETA_RAD);
        let hs = n0 + n1;
        let hperp = hs - ch * hs.dot(ch);
        let hl = hperp.length();
        let mid = (p0 + p1) * 0.5;
        if theta.abs() < 1e-9 || hl < 1e-12 {
            return straight;
        }
        let h = hperp * (1.0 / hl);
        let (st, ct) = sin_cos(theta);
        let r0 = n0 - (h * ct - ch * st);
        let r1 = n1 - (h * ct + ch * st);
        Arc {
            curve: Some(Curve {
                ch,
                h,
                mid,
                theta,
                ct,
                scale: 0.5 * len / st,
                r0,
                r1,
            }),
            ..straight
        }
    }

    /// Point and normal at parameter `t`.
    #[inline(always)]
    pub fn at(&self, t: f64) -> ArcPoint {
        let (n0, n1) = (self.n0, self.n1);
        let lerp_n = |a: DVec3, b: DVec3| (a * (1.0 - t) + b * t).normalize_or(a);
        let Some(k) = &self.curve else {
            return ArcPoint {
                p: self.p0 + self.c * t,
                n: lerp_n(n0, n1),
            };
        };
        let (theta, ch, h) = (k.theta, k.ch, k.h);
        let psi = theta * (2.0 * t - 1.0);
        // One sincos gives the point and the normal. `cos psi - cos theta`
        // cancels near the ends, but only to an absolute error of about
        // `1e-16 L / sin theta` (far below the f32 output), and the same
        // arithmetic on both sides of an edge keeps it watertight.
        let (sp, cp) = sin_cos(psi);
        let x = k.scale * sp;
        let y = k.scale * (cp - k.ct);
        let p = k.mid + ch * x + h * y;
        // In-plane arc normal, plus the endpoints' out-of-plane residuals.
        // The fallback only where needed (not evaluated eagerly).
        let n = (h * cp + ch * sp + k.r0 * (1.0 - t) + k.r1 * t)
            .try_normalize()
            .unwrap_or_else(|| lerp_n(n0, n1));
        ArcPoint { p, n }
    }
}

/// `asin a + asin b` for `a`, `b` in `[-1, 1]`: one `asin` of
/// `a sqrt(1 - b^2) + b sqrt(1 - a^2)` where that is exact (the sum within
/// a quarter turn: `a b <= 0` or `a^2 + b^2 <= 1`), else two. Symmetric in
/// `a` and `b`, bit for bit.
#[inline(always)]
pub fn asin_sum(a: f64, b: f64) -> f64 {
    if a * b <= 0.0 || a * a + b * b <= 1.0 {
        (a * (1.0 - b * b).sqrt() + b * (1.0 - a * a).sqrt())
            .clamp(-1.0, 1.0)
            .asin()
    } else {
        a.asin() + b.asin()
    }
}

/// `(sin x, cos x)`: for `|x| <= 0.8` (every arc angle but the steepest)
/// their Taylor polynomials to `x^15` and `x^16` (truncation under
/// `3e-17`, a fraction of an ulp), else the library's. Plain arithmetic,
/// so the same bits on every machine, at about a third of `sin_cos`'s cost.
/// For `|x| <= 0.25` (most arcs of a fine mesh) the polynomials stop at
/// `x^11` and `x^12`: truncation under `1e-17` relative to `sin x` and
/// `5e-20` for `cos x`, still a fraction of an ulp, four Horner steps
/// fewer each.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > 0.8 {
        return x.sin_cos();
    }
    let x2 = x * x;
    if x2 <= 0.0625 {
        let s = x
            * (1.0
                + x2 * (-1.0 / 6.0
                    + x2 * (1.0 / 120.0
                        + x2 * (-1.0 / 5040.0
                            + x2 * (1.0 / 362_880.0 + x2 * (-1.0 / 39_916_800.0))))));
        let c = 1.0
            + x2 * (-0.5
                + x2 * (1.0 / 24.0
                    + x2 * (-1.0 / 720.0
                        + x2 * (1.0 / 40_320.0
                            + x2 * (-1.0 / 3_628_800.0 + x2 * (1.0 / 479_001_600.0))))));
        return (s, c);
    }
    let s = x
        * (1.0
            + x2 * (-1.0 / 6.0
                + x2 * (1.0 / 120.0
                    + x2 * (-1.0 / 5040.0
                        + x2 * (1.0 / 362_880.0
                            + x2 * (-1.0 / 39_916_800.0
                                + x2 * (1.0 / 6_227_020_800.0
                                    + x2 * (-1.0 / 1_307_674_368_000.0))))))));
    let c = 1.0
        + x2 * (-0.5
            + x2 * (1.0 / 24.0
                + x2 * (-1.0 / 720.0
                    + x2 * (1.0 / 40_320.0
                        + x2 * (-1.0 / 3_628_800.0
                            + x2 * (1.0 / 479_001_600.0
                                + x2 * (-1.0 / 87_178_291_200.0
                                    + x2 * (1.0 / 20_922_789_888_000.0))))))));
    (s, c)
}

/// Point and normal at parameter `t` on the arc from `(p0, n0)` to `(p1, n1)`.
#[inline]
pub fn arc(p0: DVec3, n0: DVec3, p1: DVec3, n1: DVec3, t: f64) -> ArcPoint {
    Arc::new(p0, n0, p1, n1).at(t)
}

/// Point at `t` on the arc edge curve.
#[inline]
pub fn edge_point(p0: DVec3, n0: DVec3, p1: DVec3, n1: DVec3, t: f64) -> DVec3 {
    arc(p0, n0, p1, n1, t).p
}

/// Side-vertex interior point of the triangle `p` (corner normals `n`) at
/// barycentric `b`.
#[inline]
pub fn patch_point(p: &[DVec3; 3], n: &[DVec3; 3], b: [f64; 3]) -> DVec3 {
    patch_point_with(&side_arcs(p, n), p, n, b)
}

/// The arcs [`patch_point`] takes opposite each corner `k` (from corner
/// `k + 1` to corner `k + 2`), to be built once per triangle.
#[inline]
pub fn side_arcs(p: &[DVec3; 3], n: &[DVec3; 3]) -> [Arc; 3] {
    [0, 1, 2].map(|k| {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        Arc::new(p[i], n[i], p[j], n[j])
    })
}

/// [`patch_point`] with the side arcs from [`side_arcs`] (bitwise the same
/// result).
#[inline]
pub fn patch_point_with(arcs: &[Arc; 3], p: &[DVec3; 3], n: &[DVec3; 3], b: [f64; 3]) -> DVec3 {
    // A corner first: nothing is evaluated there.
    for k in 0..3 {
        if b[(k + 1) % 3] + b[(k + 2) % 3] <= 1e-300 {
            return p[k];
        }
    }
    let mut sum = DVec3::ZERO;
    for k in 0..3 {
        let (i, j) = ((k + 1) % 3, (k + 2) % 3);
        let s = b[i] + b[j];
        let e = arcs[k].at(b[j] / s);
        sum += arc(e.p, e.n, p[k], n[k], b[k]).p;
    }
    sum / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_circle_is_reproduced() {
        let (p0, p1) = (DVec3::X, DVec3::Y);
        for t in [0.1, 0.25, 0.5, 0.9] {
            let a = arc(p0, DVec3::X, p1, DVec3::Y, t);
            assert!((a.p.length() - 1.0).abs() < 1e-14, "{t}: {:?}", a.p);
            assert!((a.n - a.p).length() < 1e-14);
        }
        // Equal steps in t give equal chords.
        let q = |t| edge_point(p0, DVec3::X, p1, DVec3::Y, t);
        let d1 = (q(0.25) - q(0.0)).length();
        let d2 = (q(0.5) - q(0.25)).length();
        assert!((d1 - d2).abs() < 1e-14);
    }

    #[test]
    fn symmetric_in_its_endpoints() {
        let (p0, p1) = (DVec3::new(0.1, 0.2, 0.3), DVec3::new(1.0, -0.4, 0.2));
        let n0 = DVec3::new(0.2, 0.1, 1.0).normalize();
        let n1 = DVec3::new(-0.3, 0.4, 1.0).normalize();
        let a = edge_point(p0, n0, p1, n1, 0.3);
        let b = edge_point(p1, n1, p0, n0, 0.7);
        assert!((a - b).length() < 1e-13);
    }

    #[test]
    fn octant_interior_lies_on_the_sphere() {
        let p = [DVec3::X, DVec3::Y, DVec3::Z];
        let mut worst: f64 = 0.0;
        for i in 0..=10 {
            for j in 0..=(10 - i) {
                let b = [i as f64 / 10.0, j as f64 / 10.0, (10 - i - j) as f64 / 10.0];
                let q = patch_point(&p, &p, b);
                worst = worst.max((q.length() - 1.0).abs());
            }
        }
        assert!(worst < 5e-3, "radial error {worst}");
    }

    #[test]
    fn polynomial_sin_cos_matches_the_library() {
        let mut worst: f64 = 0.0;
        for i in -2000..=2000 {
            let x = i as f64 * 1e-3;
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        assert!(worst < 4e-16, "{worst}");
    }

    #[test]
    fn short_polynomials_are_within_an_ulp_of_the_long_ones() {
        // The long ones (to x^15, x^16) below 0.25, term by term.
        let long = |x: f64| {
            let x2 = x * x;
            let (mut s, mut c, mut ts, mut tc) = (0.0, 0.0, x, 1.0);
            for k in 0..8 {
                s += ts;
                c += tc;
                let k = k as f64;
                ts *= -x2 / ((2.0 * k + 2.0) * (2.0 * k + 3.0));
                tc *= -x2 / ((2.0 * k + 1.0) * (2.0 * k + 2.0));
            }
            (s, c + tc)
        };
        let mut worst: f64 = 0.0;
        for i in -2500..=2500 {
            let x = i as f64 * 1e-4;
            let (s, c) = sin_cos(x);
            let (s1, c1) = long(x);
            let (s0, c0) = x.sin_cos();
            assert!((s - s1).abs() <= 2.0 * f64::EPSILON * s0.abs(), "{x}");
            assert!((c - c1).abs() <= 2.0 * f64::EPSILON, "{x}");
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        assert!(worst < 4e-16, "{worst}");
    }

    #[test]
    fn asin_sum_is_the_sum_of_two_asin() {
        let mut worst: f64 = 0.0;
        for i in -40..=40 {
            for j in -40..=40 {
                let (a, b) = (i as f64 / 40.0, j as f64 / 40.0);
                let d = (asin_sum(a, b) - (a.asin() + b.asin())).abs();
                // asin's slope grows without bound near +-1 (and so near
                // a sum of a quarter turn).
                let tol = if a.abs().max(b.abs()) < 0.99 && a * a + b * b < 0.99 {
                    1e-13
                } else {
                    1e-7
                };
                assert!(d < tol, "{a} {b}: {d}");
                worst = worst.max(d);
                assert_eq!(asin_sum(a, b).to_bits(), asin_sum(b, a).to_bits());
            }
        }
        eprintln!("asin_sum worst {worst}");
    }

    #[test]
    fn flipped_normal_bulge_is_bounded() {
        let (p0, p1) = (DVec3::ZERO, DVec3::X);
        let q = edge_point(p0, DVec3::X * -1.0, p1, DVec3::X, 0.5);
        assert!(q.length() < 0.75);
    }
}
