//! Triangulation of the polygons that OBJ and PLY faces may hold.
//!
//! A polygon with `n > 3` corners is projected onto its best-fit plane
//! (the plane through the centroid with Newell's normal, which is exact for
//! planar polygons and the least-squares-like choice for slightly warped
//! ones). Then:
//!
//! - **convex** in that plane (every turn to the same side and a total
//!   turning of one full circle, so star polygons such as the pentagram do
//!   not count): a fan from the first corner, `n - 2` triangles;
//! - **non-convex**: a constrained Delaunay triangulation (spade's CDT) of
//!   the projected corners with the polygon's sides as constraints; the
//!   triangles whose centroid lies outside the polygon (even-odd rule) are
//!   dropped, leaving `n - 2` triangles for a simple polygon;
//! - **unusable** (zero area, self-intersecting sides, non-finite
//!   coordinates): a fan, which keeps the face's corners connected as the
//!   file states them. [`PolygonMethod::FanFallback`] reports this.
//!
//! Triangles keep the polygon's orientation: counter-clockwise about the
//! Newell normal, which is the orientation of the corner order.

use glam::{DVec2, DVec3, Vec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

/// How a polygon was triangulated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolygonMethod {
    /// Fewer than 3 corners: nothing emitted.
    Skipped,
    /// Exactly 3 corners: emitted as is.
    Triangle,
    /// Convex: a fan from the first corner.
    Fan,
    /// Non-convex: constrained Delaunay triangulation in the polygon's plane.
    Cdt,
    /// Degenerate or self-intersecting: a fan from the first corner.
    FanFallback,
}

fn fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    for i in 1..poly.len() - 1 {
        out.push([poly[0], poly[i], poly[i + 1]]);
    }
}

/// Triangulates polygon `poly` (indices into `positions`, all in range) and
/// appends the triangles to `out`.
///
/// # Panics
/// If an index of `poly` is out of range of `positions`.
pub fn triangulate_polygon(
    positions: &[Vec3],
    poly: &[u32],
    out: &mut Vec<[u32; 3]>,
) -> PolygonMethod {
    match poly.len() {
        0..=2 => return PolygonMethod::Skipped,
        3 => {
            out.push([poly[0], poly[1], poly[2]]);
            return PolygonMethod::Triangle;
        }
        _ => {}
    }
    let p: Vec<DVec3> = poly
        .iter()
        .map(|&i| positions[i as usize].as_dvec3())
        .collect();
    let Some(q) = project_to_plane(&p) else {
        fan(poly, out);
        return PolygonMethod::FanFallback;
    };
    if is_convex(&q) {
        fan(poly, out);
        return PolygonMethod::Fan;
    }
    match cdt(&q) {
        Some(tris) => {
            out.extend(tris.into_iter().map(|t| t.map(|k| poly[k])));
            PolygonMethod::Cdt
        }
        None => {
            fan(poly, out);
            PolygonMethod::FanFallback
        }
    }
}

/// Corners in 2-D coordinates of the best-fit plane, oriented so that the
/// polygon is counter-clockwise; `None` when the polygon has no area or a
/// coordinate is not finite.
fn project_to_plane(p: &[DVec3]) -> Option<Vec<DVec2>> {
    let c = p.iter().copied().sum::<DVec3>() / p.len() as f64;
    let mut n = DVec3::ZERO;
    let mut scale = 0.0f64;
    for i in 0..p.len() {
        let (a, b) = (p[i] - c, p[(i + 1) % p.len()] - c);
        n += a.cross(b);
        scale = scale.max(a.length_squared());
    }
    let len = n.length();
    if !len.is_finite() || !scale.is_finite() || len <= 1e-12 * scale {
        return None;
    }
    let n = n / len;
    let u = n.any_orthonormal_vector();
    let v = n.cross(u);
    Some(
        p.iter()
            .map(|&x| DVec2::new((x - c).dot(u), (x - c).dot(v)))
            .collect(),
    )
}

fn is_convex(q: &[DVec2]) -> bool {
    let n = q.len();
    let scale = q.iter().map(|x| x.length_squared()).fold(0.0, f64::max);
    let mut turning = 0.0f64;
    for i in 0..n {
        let e0 = q[(i + 1) % n] - q[i];
        let e1 = q[(i + 2) % n] - q[(i + 1) % n];
        if e0.perp_dot(e1) < -1e-12 * scale {
            return false;
        }
        turning += e0.perp_dot(e1).atan2(e0.dot(e1));
    }
    (turning - std::f64::consts::TAU).abs() < 1e-6
}

/// Even-odd point-in-polygon test.
fn inside(q: &[DVec2], x: DVec2) -> bool {
    let mut c = false;
    let n = q.len();
    for i in 0..n {
        let (a, b) = (q[i], q[(i + 1) % n]);
        if (a.y > x.y) != (b.y > x.y) {
            let t = (x.y - a.y) / (b.y - a.y);
            if x.x < a.x + t * (b.x - a.x) {
                c = !c;
            }
        }
    }
    c
}

/// Constrained Delaunay triangulation of a simple polygon given CCW in 2-D;
/// triangles as corner numbers. `None` if the sides intersect, corners
/// coincide, or spade rejects a coordinate.
fn cdt(q: &[DVec2]) -> Option<Vec<[usize; 3]>> {
    let mut t: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::new();
    let mut handles = Vec::with_capacity(q.len());
    for x in q {
        let h = t.insert(Point2::new(x.x, x.y)).ok()?;
        handles.push(h);
    }
    // Handle index -> corner; coincident corners would make the polygon
    // non-simple.
    let mut corner_of = vec![usize::MAX; t.num_vertices()];
    for (k, h) in handles.iter().enumerate() {
        let slot = corner_of.get_mut(h.index())?;
        if *slot != usize::MAX {
            return None;
        }
        *slot = k;
    }
    for k in 0..q.len() {
        let (a, b) = (handles[k], handles[(k + 1) % q.len()]);
        if t.try_add_constraint(a, b).is_empty() {
            return None;
        }
    }
    let mut tris = Vec::with_capacity(q.len() - 2);
    for f in t.inner_faces() {
        let vs = f.vertices();
        let k = vs.map(|v| {
            corner_of
                .get(v.fix().index())
                .copied()
                .unwrap_or(usize::MAX)
        });
        if k.contains(&usize::MAX) {
            return None;
        }
        let centroid = (q[k[0]] + q[k[1]] + q[k[2]]) / 3.0;
        if inside(q, centroid) {
            tris.push(k);
        }
    }
    (tris.len() == q.len() - 2).then_some(tris)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn area2(p: &[Vec3], t: &[[u32; 3]]) -> f64 {
        t.iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| p[i as usize].as_dvec3());
                (b - a).cross(c - a).z
            })
            .sum()
    }

    fn shoelace2(p: &[Vec3]) -> f64 {
        (0..p.len())
            .map(|i| {
                let (a, b) = (p[i], p[(i + 1) % p.len()]);
                (a.x as f64) * (b.y as f64) - (b.x as f64) * (a.y as f64)
            })
            .sum()
    }

    #[test]
    fn convex_quad_is_a_fan() {
        let p = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let mut out = Vec::new();
        assert_eq!(
            triangulate_polygon(&p, &[0, 1, 2, 3], &mut out),
            PolygonMethod::Fan
        );
        assert_eq!(out, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn l_shape_uses_cdt_and_stays_inside() {
        // An L: the fan from corner 0 would cover the notch.
        let p: Vec<Vec3> = [
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (0.0, 2.0),
            (0.0, 0.0),
            (2.0, 0.0),
        ]
        .iter()
        .map(|&(x, y)| Vec3::new(x, y, 0.0))
        .collect();
        let mut out = Vec::new();
        let m = triangulate_polygon(&p, &[0, 1, 2, 3, 4, 5], &mut out);
        assert_eq!(m, PolygonMethod::Cdt);
        assert_eq!(out.len(), 4);
        assert!((area2(&p, &out) - shoelace2(&p)).abs() < 1e-9);
        for t in &out {
            let [a, b, c] = t.map(|i| p[i as usize].as_dvec3());
            assert!((b - a).cross(c - a).z > 0.0, "orientation kept");
        }
    }

    #[test]
    fn pentagram_is_not_convex_and_falls_back() {
        let p: Vec<Vec3> = (0..5)
            .map(|k| {
                let a = (2 * k) as f32 * std::f32::consts::TAU / 5.0;
                Vec3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        let mut out = Vec::new();
        let m = triangulate_polygon(&p, &[0, 1, 2, 3, 4], &mut out);
        assert_eq!(m, PolygonMethod::FanFallback);
        assert_eq!(out.len(), 3);
    }

    #[test]
    fn collinear_polygon_falls_back_to_fan() {
        let p: Vec<Vec3> = (0..4).map(|k| Vec3::new(k as f32, 0.0, 0.0)).collect();
        let mut out = Vec::new();
        assert_eq!(
            triangulate_polygon(&p, &[0, 1, 2, 3], &mut out),
            PolygonMethod::FanFallback
        );
        assert_eq!(out.len(), 2);
    }

    proptest! {
        /// A star-shaped polygon (random radius at increasing angles) is
        /// simple: its triangulation has n - 2 triangles covering exactly
        /// its area, and is oriented like the polygon.
        #[test]
        fn star_shaped_polygons_are_covered_exactly(
            radii in proptest::collection::vec(0.2f32..2.0, 4..24),
            tilt in -1.0f32..1.0,
        ) {
            let n = radii.len();
            let rot = glam::Quat::from_rotation_x(tilt);
            let flat: Vec<Vec3> = radii.iter().enumerate().map(|(k, r)| {
                let a = k as f32 * std::f32::consts::TAU / n as f32;
                Vec3::new(r * a.cos(), r * a.sin(), 0.0)
            }).collect();
            let p: Vec<Vec3> = flat.iter().map(|&x| rot * x).collect();
            let poly: Vec<u32> = (0..n as u32).collect();
            let mut out = Vec::new();
            let m = triangulate_polygon(&p, &poly, &mut out);
            prop_assert!(m == PolygonMethod::Fan || m == PolygonMethod::Cdt);
            prop_assert_eq!(out.len(), n - 2);
            let area: f64 = area2(&flat, &out);
            let expect = shoelace2(&flat);
            prop_assert!((area - expect).abs() < 1e-4 * expect, "{} vs {}", area, expect);
        }
    }
}
