//! The subdivision schemes as one typed option, and the two evaluations every
//! adaptive scheme provides: a point on an edge curve (from the edge's data
//! alone, so both triangles of an edge get bitwise the same point) and a
//! point inside a triangle.
//!
//! Interior points of the Phong and arc schemes come from patches built on
//! the triangle's own corner normals; where an edge curve uses other normals
//! (a crease evaluated from its crease tangent, see [`crate::normals`]) or
//! is straight (a non-manifold edge), the patch is corrected by a Coons-style
//! term that is exactly the difference between the edge curve and the
//! patch boundary on that edge and fades to zero at the opposite corner:
//! `P(b) = S(b) + sum_k (1 - b_opp(k)) (E_k(t_k) - S(side_k(t_k)))`,
//! `t_k = b_{k+1} / (b_k + b_{k+1})`. Interior points then meet the shared
//! edge points without a gap.

use std::fmt;
use std::str::FromStr;

use glam::DVec3;

use crate::{arc, linear, phong, pn, pn_aen};

/// A subdivision scheme.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Scheme {
    /// Flat: new points on the input's facets (the midpoint/Sierpinski
    /// baseline), with the adaptive per-edge tessellation.
    Linear,
    /// Curved PN triangles (Vlachos 2001), each triangle from its own corner
    /// normals: cracks where normals are split (shown on purpose).
    Pn,
    /// Crack-free PN with averaged adjacent edge control points (McDonald
    /// and Kilgard 2010).
    PnAen,
    /// Phong tessellation (Boubekeur and Alexa 2008), shape factor 3/4.
    Phong,
    /// Circular-arc edges and side-vertex interior: reproduces circles and
    /// spheres from point-normal pairs. The default (it wins the accuracy
    /// chart, docs/subdivision.md).
    #[default]
    Arc,
    /// Loop subdivision (topology-based, approximating), uniform levels
    /// until every edge is at most Lmax: a baseline, not adaptive.
    Loop,
}

impl Scheme {
    /// Every scheme, in chart order.
    pub const ALL: [Scheme; 6] = [
        Scheme::Linear,
        Scheme::Pn,
        Scheme::PnAen,
        Scheme::Phong,
        Scheme::Arc,
        Scheme::Loop,
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Linear => "linear",
            Scheme::Pn => "pn",
            Scheme::PnAen => "pn-aen",
            Scheme::Phong => "phong",
            Scheme::Arc => "arc",
            Scheme::Loop => "loop",
        }
    }

    /// True when the two sides of an edge whose normals differ build two
    /// different curves (plain PN only).
    pub fn cracks_at_split_normals(self) -> bool {
        self == Scheme::Pn
    }
}

impl fmt::Display for Scheme {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A scheme name that is not known.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown scheme `{0}`; expected one of linear, pn, pn-aen, phong, arc, loop")]
pub struct UnknownScheme(pub String);

impl FromStr for Scheme {
    type Err = UnknownScheme;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Scheme::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownScheme(s.to_string()))
    }
}

/// What a scheme knows about one undirected edge, in canonical order
/// (endpoint 0 is the lower welded vertex index).
#[derive(Clone, Copy, Debug)]
pub struct EdgeData {
    /// Endpoints, metres.
    pub p: [DVec3; 2],
    /// The normals the shared edge curve uses at the two endpoints (the
    /// corner normal on smooth edges, the crease rule elsewhere).
    pub n: [DVec3; 2],
    /// The corner normals each side's triangle has at the two endpoints
    /// (`side_n[1] == side_n[0]` for one-sided edges).
    pub side_n: [[DVec3; 2]; 2],
    /// Number of sides (triangles) that use the edge, capped at 2.
    pub sides: u8,
    /// Evaluate as a straight line (non-manifold edges: all their faces
    /// share the same points).
    pub straight: bool,
}

impl EdgeData {
    /// True when the sides disagree on a normal (split normals).
    pub fn split(&self) -> bool {
        self.sides == 2 && self.side_n[0] != self.side_n[1]
    }
}

/// Point at canonical parameter `t` on the curve of edge `e` as side `side`
/// (0 or 1) sees it. Only [`Scheme::Pn`] distinguishes the sides.
#[inline]
pub fn edge_point(scheme: Scheme, e: &EdgeData, side: usize, t: f64) -> DVec3 {
    let [p0, p1] = e.p;
    if e.straight {
        return linear::edge_point(p0, p1, t);
    }
    match scheme {
        Scheme::Linear | Scheme::Loop => linear::edge_point(p0, p1, t),
        Scheme::Pn => {
            let n = e.side_n[side.min(1)];
            pn::edge_point(p0, n[0], p1, n[1], t)
        }
        Scheme::PnAen => pn_aen::edge_point(p0, p1, &e.side_n[..e.sides.max(1) as usize], t),
        Scheme::Phong => phong::edge_point(p0, e.n[0], p1, e.n[1], t),
        Scheme::Arc => arc::edge_point(p0, e.n[0], p1, e.n[1], t),
    }
}

/// One triangle as the interior evaluation sees it.
#[derive(Clone, Copy, Debug)]
pub struct TriCtx<'a> {
    /// Corners, metres.
    pub p: [DVec3; 3],
    /// This triangle's corner normals.
    pub n: [DVec3; 3],
    /// Side `k` (corner `k` → corner `k+1`): its edge.
    pub edges: [&'a EdgeData; 3],
    /// Side `k` runs against the edge's canonical order.
    pub reversed: [bool; 3],
    /// Which side of its edge this triangle is (0 or 1).
    pub side: [usize; 3],
    /// The arc scheme's side arcs ([`arc::side_arcs`] of `p`, `n`), built
    /// once per triangle; `None` evaluates them per point.
    pub arcs: Option<[arc::Arc; 3]>,
}

impl TriCtx<'_> {
    /// Point on side `k` at side parameter `s` (0 at corner `k`).
    #[inline]
    pub fn side_point(&self, scheme: Scheme, k: usize, s: f64) -> DVec3 {
        let t = if self.reversed[k] { 1.0 - s } else { s };
        edge_point(scheme, self.edges[k], self.side[k], t)
    }

    /// True when the patch's own boundary on side `k` differs from the edge
    /// curve, so the Coons correction is needed.
    fn needs_correction(&self, scheme: Scheme, k: usize) -> bool {
        let e = self.edges[k];
        if e.straight {
            return !matches!(scheme, Scheme::Linear | Scheme::Loop);
        }
        match scheme {
            Scheme::Linear | Scheme::Loop | Scheme::Pn | Scheme::PnAen => false,
            Scheme::Phong | Scheme::Arc => {
                let (a, b) = (self.n[k], self.n[(k + 1) % 3]);
                let (ea, eb) = if self.reversed[k] {
                    (e.n[1], e.n[0])
                } else {
                    (e.n[0], e.n[1])
                };
                a != ea || b != eb
            }
        }
    }
}

#[inline]
fn patch(scheme: Scheme, tri: &TriCtx, b: [f64; 3]) -> DVec3 {
    match scheme {
        Scheme::Linear | Scheme::Loop => linear::patch_point(&tri.p, b),
        Scheme::Pn => pn::patch_point(&tri.p, &tri.n, b),
        Scheme::PnAen => {
            let mut c = [[DVec3::ZERO; 2]; 3];
            for (k, ck) in c.iter_mut().enumerate() {
                let e = tri.edges[k];
                let k2 = if e.straight {
                    let (p0, p1) = (e.p[0], e.p[1]);
                    [(2.0 * p0 + p1) / 3.0, (p0 + 2.0 * p1) / 3.0]
                } else {
                    pn_aen::edge_controls(e.p[0], e.p[1], &e.side_n[..e.sides.max(1) as usize])
                };
                *ck = if tri.reversed[k] { [k2[1], k2[0]] } else { k2 };
            }
            pn::patch_from_controls(&tri.p, &c, b)
        }
        Scheme::Phong => phong::patch_point(&tri.p, &tri.n, b),
        Scheme::Arc => match &tri.arcs {
            Some(a) => arc::patch_point_with(a, &tri.p, &tri.n, b),
            None => arc::patch_point(&tri.p, &tri.n, b),
        },
    }
}

/// Point inside triangle `tri` at barycentric `b` (corrected to meet the
/// shared edge curves, see the module doc).
#[inline]
pub fn interior_point(scheme: Scheme, tri: &TriCtx, b: [f64; 3]) -> DVec3 {
    let mut q = patch(scheme, tri, b);
    for k in 0..3 {
        if !tri.needs_correction(scheme, k) {
            continue;
        }
        let (i, j, o) = (k, (k + 1) % 3, (k + 2) % 3);
        let s = b[i] + b[j];
        if s <= 1e-300 {
            continue;
        }
        let t = b[j] / s;
        let mut bs = [0.0; 3];
        bs[i] = 1.0 - t;
        bs[j] = t;
        let d = tri.side_point(scheme, k, t) - patch(scheme, tri, bs);
        q += d * (1.0 - b[o]);
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for s in Scheme::ALL {
            assert_eq!(s.name().parse::<Scheme>(), Ok(s));
        }
        assert!("butterfly".parse::<Scheme>().is_err());
    }

    #[test]
    fn corrected_interior_meets_a_crease_curve() {
        let p = [DVec3::X, DVec3::Y, DVec3::Z];
        let n = [DVec3::X, DVec3::Y, DVec3::Z];
        let crease = EdgeData {
            p: [p[0], p[1]],
            n: [DVec3::new(1.0, 1.0, 0.0).normalize(); 2],
            side_n: [[p[0], p[1]]; 2],
            sides: 2,
            straight: false,
        };
        let e1 = EdgeData {
            p: [p[1], p[2]],
            n: [p[1], p[2]],
            side_n: [[p[1], p[2]]; 2],
            sides: 2,
            straight: false,
        };
        let e2 = EdgeData {
            p: [p[0], p[2]],
            n: [p[0], p[2]],
            side_n: [[p[0], p[2]]; 2],
            sides: 2,
            straight: false,
        };
        let tri = TriCtx {
            p,
            n,
            edges: [&crease, &e1, &e2],
            reversed: [false, false, true],
            side: [0; 3],
            arcs: Some(arc::side_arcs(&p, &n)),
        };
        for scheme in [Scheme::Arc, Scheme::Phong] {
            let near = interior_point(scheme, &tri, [0.5, 0.5 - 1e-9, 1e-9]);
            let on = edge_point(scheme, &crease, 0, 0.5 - 1e-9);
            assert!((near - on).length() < 1e-6, "{scheme}");
        }
    }
}
