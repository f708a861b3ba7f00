//! Accuracy and failure cases of the schemes on procedural meshes with known
//! geometry (the icosahedron and torus with exact normals, split-normal
//! solids), plus the output invariants they must keep.

use glam::{DVec3, Vec3};
use uts_mesh::{procedural, Edges, Mesh};
use uts_subdiv::{subdivide, NonManifoldPolicy, Scheme, SubdivError, SubdivOptions};

fn run(m: &Mesh, lmax: f64, scheme: Scheme) -> uts_subdiv::Subdivided {
    subdivide(m, &SubdivOptions::new(lmax).with_scheme(scheme), None).unwrap()
}

fn max_radial_error(m: &Mesh) -> f64 {
    m.positions
        .iter()
        .map(|p| (p.as_dvec3().length() - 1.0).abs())
        .fold(0.0, f64::max)
}

/// Distance of a point from the torus surface (major 1, minor 0.3).
fn torus_error(p: DVec3) -> f64 {
    let ring = DVec3::new(p.x, p.y, 0.0).normalize() * 1.0;
    ((p - ring).length() - 0.3).abs()
}

#[test]
fn icosahedron_radial_error_per_scheme() {
    let ico = procedural::icosahedron();
    let mut errs = Vec::new();
    for s in [
        Scheme::Linear,
        Scheme::Pn,
        Scheme::PnAen,
        Scheme::Phong,
        Scheme::Arc,
    ] {
        let e = max_radial_error(&run(&ico, 0.05, s).mesh);
        eprintln!(
            "icosahedron, Lmax 0.05: {s} max radial error {:.3} %",
            100.0 * e
        );
        errs.push(e);
    }
    // Reference figures of the issue: flat 20.5 %, PN 5.9 %, Phong 2.7 %.
    assert!((errs[0] - 0.205).abs() < 0.01, "linear {}", errs[0]);
    assert!(errs[1] > 0.03 && errs[1] < 0.08, "pn {}", errs[1]);
    assert!(errs[3] > 0.015 && errs[3] < 0.04, "phong {}", errs[3]);
    // The circle-reproducing scheme must be below 1 %.
    assert!(errs[4] < 0.01, "arc {}", errs[4]);
}

#[test]
fn torus_error_arc_beats_flat_and_pn() {
    let t = procedural::torus(1.0, 0.3, 12, 6);
    let err = |s| {
        run(&t, 0.03, s)
            .mesh
            .positions
            .iter()
            .map(|p| torus_error(p.as_dvec3()))
            .fold(0.0, f64::max)
            / 0.3
    };
    let (lin, pn, arc) = (err(Scheme::Linear), err(Scheme::Pn), err(Scheme::Arc));
    eprintln!("torus 12x6, error / minor radius: linear {lin:.4} pn {pn:.4} arc {arc:.4}");
    assert!(arc < pn && arc < lin / 4.0);
}

/// A closed cylinder with split normals at its rims: cap normals axial,
/// side normals radial (as a file with hard edges stores it).
fn split_cylinder(n: u32) -> Mesh {
    let (mut pos, mut nrm, mut tris) = (Vec::new(), Vec::new(), Vec::new());
    let ring = |i: u32, z: f32| {
        let a = std::f32::consts::TAU * i as f32 / n as f32;
        Vec3::new(a.cos(), a.sin(), z)
    };
    // Side.
    for i in 0..n {
        for z in [-1.0, 1.0] {
            let p = ring(i, z);
            pos.push(p);
            nrm.push(Vec3::new(p.x, p.y, 0.0));
        }
    }
    for i in 0..n {
        let (a, b) = (2 * i, 2 * ((i + 1) % n));
        tris.push([a, b, b + 1]);
        tris.push([a, b + 1, a + 1]);
    }
    // Caps with a centre vertex.
    for (z, nz) in [(-1.0f32, -1.0f32), (1.0, 1.0)] {
        let c = pos.len() as u32;
        pos.push(Vec3::new(0.0, 0.0, z));
        nrm.push(Vec3::new(0.0, 0.0, nz));
        for i in 0..n {
            pos.push(ring(i, z));
            nrm.push(Vec3::new(0.0, 0.0, nz));
        }
        for i in 0..n {
            let (a, b) = (c + 1 + i, c + 1 + (i + 1) % n);
            tris.push(if nz > 0.0 { [c, a, b] } else { [c, b, a] });
        }
    }
    let mut m = Mesh::new(pos, tris);
    m.normals = Some(nrm);
    m
}

fn welded_boundary_edges(m: &Mesh) -> usize {
    let w = uts_mesh::weld_by_position(m).mesh;
    Edges::build(&w).summary(&w).boundary_edges
}

#[test]
fn plain_pn_cracks_at_split_normals_and_crack_free_schemes_do_not() {
    let cyl = split_cylinder(8);
    let pn = run(&cyl, 0.1, Scheme::Pn);
    assert!(pn.report.cracked_edges >= 16, "{}", pn.report.cracked_edges);
    // The cracks: boundary edges even after welding by position.
    assert!(welded_boundary_edges(&pn.mesh) > 0);
    for s in [Scheme::PnAen, Scheme::Phong, Scheme::Arc, Scheme::Linear] {
        let r = run(&cyl, 0.1, s);
        assert_eq!(r.report.cracked_edges, 0);
        assert_eq!(welded_boundary_edges(&r.mesh), 0, "{s}");
        assert!(r.report.output.longest_edge_m <= 0.1);
    }
    // The arc scheme reproduces the circular rim from its crease tangents:
    // the rim point between two ring vertices lies on the circle (a chord's
    // midpoint would be at radius cos 22.5° = 0.924).
    let arc = run(&cyl, 0.1, Scheme::Arc).mesh;
    for i in 0..8 {
        let a = std::f32::consts::TAU * (i as f32 + 0.5) / 8.0;
        let on_rim = arc.positions.iter().any(|p| {
            p.z == 1.0
                && (p.y.atan2(p.x) - a).abs() < 0.02
                && (p.truncate().length() - 1.0).abs() < 1e-5
        }) || arc.positions.iter().any(|p| {
            p.z == 1.0
                && ((p.y.atan2(p.x) + std::f32::consts::TAU) - a).abs() < 0.02
                && (p.truncate().length() - 1.0).abs() < 1e-5
        });
        assert!(on_rim, "no rim point on the circle near angle {a}");
    }
}

#[test]
fn box_with_split_normals_stays_a_box() {
    // The Khronos box's normals are perpendicular to every edge, so even
    // plain PN builds straight edges there: no crack, and every scheme
    // keeps the flat faces.
    let cube = procedural::cube_split_normals();
    for s in [Scheme::Pn, Scheme::PnAen, Scheme::Arc, Scheme::Phong] {
        let r = run(&cube, 0.3, s);
        assert_eq!(welded_boundary_edges(&r.mesh), 0, "{s}");
        let worst = r
            .mesh
            .positions
            .iter()
            .map(|p| (p.abs().max_element() - 1.0).abs())
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-5, "{s}: off the faces by {worst}");
    }
}

#[test]
fn open_grid_keeps_its_boundary_loop() {
    let g = procedural::grid(3, 2, 1.0);
    let r = run(&g, 0.3, Scheme::Arc);
    let e = Edges::build(&r.mesh);
    let loops = e.boundary_loops(&r.mesh).unwrap();
    assert_eq!(loops.len(), 1);
    assert_eq!(e.summary(&r.mesh).non_manifold_edges, 0);
}

#[test]
fn triangle_limit_is_checked_before_allocation() {
    let ico = procedural::icosahedron();
    let e = subdivide(
        &ico,
        &SubdivOptions::new(1e-4).with_max_triangles(1_000_000),
        None,
    )
    .unwrap_err();
    match e {
        SubdivError::TooManyTriangles {
            predicted, limit, ..
        } => {
            assert!(predicted > 1_000_000_000, "{predicted}");
            assert_eq!(limit, 1_000_000);
        }
        other => panic!("{other}"),
    }
    // Just below the exact prediction: refused with the exact count.
    let ok = run(&ico, 0.05, Scheme::Linear);
    let exact = ok.report.predicted_triangles;
    let e = subdivide(
        &ico,
        &SubdivOptions::new(0.05)
            .with_scheme(Scheme::Linear)
            .with_max_triangles(exact - 1),
        None,
    )
    .unwrap_err();
    assert!(
        matches!(e, SubdivError::TooManyTriangles { predicted, exact: true, .. } if predicted == exact),
        "{e}"
    );
    assert!(matches!(
        subdivide(&ico, &SubdivOptions::new(f64::NAN), None),
        Err(SubdivError::BadLmax { .. })
    ));
}

#[test]
fn non_manifold_edge_refused_by_name_or_kept_straight() {
    let mut m = procedural::icosahedron();
    m.normals = None;
    let [a, b, _] = m.triangles[0];
    m.positions.push(Vec3::splat(2.0));
    m.triangles.push([a, b, 12]);
    let e = subdivide(
        &m,
        &SubdivOptions::new(0.2).with_non_manifold(NonManifoldPolicy::Refuse),
        None,
    )
    .unwrap_err();
    assert!(e.to_string().contains("non-manifold"), "{e}");
    let r = run(&m, 0.2, Scheme::Arc);
    assert!(r.report.output.edges.non_manifold_edges >= 1);
    assert!(r.report.output.longest_edge_m <= 0.2);
}

#[test]
fn flipped_and_zero_normals_are_reported_and_replaced() {
    let mut m = procedural::icosahedron();
    let n = m.normals.as_mut().unwrap();
    n[3] = -n[3];
    n[4] = Vec3::ZERO;
    let r = run(&m, 0.1, Scheme::Arc);
    assert_eq!(r.report.normals.flipped_normals, 5);
    assert_eq!(r.report.normals.zero_normals, 5);
    assert!(max_radial_error(&r.mesh) < 0.2);
}

#[test]
fn degenerate_and_needle_triangles_are_handled() {
    let m = Mesh::new(
        vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.5, 0.0, 0.0),
            Vec3::new(0.5, 1e-4, 0.0),
            Vec3::new(0.5, 1.0, 0.0),
        ],
        // A zero-area sliver, a needle, a repeated index, a normal triangle.
        vec![[0, 1, 2], [0, 1, 3], [0, 0, 1], [0, 1, 4]],
    );
    let r = run(&m, 0.1, Scheme::Arc);
    assert_eq!(r.report.normals.dropped_degenerate, 1);
    assert!(r.report.normals.zero_area_triangles >= 1);
    assert!(r.report.output.longest_edge_m <= 0.1);
}

#[test]
fn conforming_and_deterministic_across_thread_counts() {
    let t = procedural::torus(1.0, 0.3, 10, 5);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap();
    let a = one.install(|| run(&t, 0.02, Scheme::Arc).mesh);
    let b = three.install(|| run(&t, 0.02, Scheme::Arc).mesh);
    assert_eq!(a, b);
    let s = Edges::build(&a).summary(&a);
    assert!(s.closed && s.non_manifold_edges == 0 && s.euler_characteristic == 0);
}

#[test]
fn extreme_lmax_larger_than_the_mesh_copies_it() {
    let ico = procedural::icosahedron();
    let r = run(&ico, 10.0, Scheme::Arc);
    assert_eq!(r.report.output_triangles, 20);
}

#[test]
fn lmax_below_the_f32_spacing_is_refused_and_subnormal_meshes_meet_it() {
    // A triangle at a 1e5 m offset: f32 spacing there is 7.8e-3 m, and an
    // Lmax of 0.05 m failed condition (1) instead of being refused.
    let o = 1e5f32;
    let far = Mesh::new(
        vec![
            Vec3::new(o, o, o),
            Vec3::new(o + 1.0, o, o),
            Vec3::new(o, o + 1.0, o),
        ],
        vec![[0, 1, 2]],
    );
    let e = subdivide(&far, &SubdivOptions::new(0.05), None).unwrap_err();
    assert!(
        matches!(e, SubdivError::LmaxBelowPrecision { min_lmax_m, .. } if min_lmax_m > 0.05),
        "{e}"
    );
    let ok = subdivide(&far, &SubdivOptions::new(0.1), None).unwrap();
    assert!(ok.report.output.longest_edge_over_lmax <= 1.0);
    // Subnormal coordinates: the margin covers their absolute spacing
    // (2^-149); the longest edge was 1.0077 Lmax.
    let d = 1e-40f32;
    let tiny = Mesh::new(
        vec![Vec3::ZERO, Vec3::new(d, 0.0, 0.0), Vec3::new(0.0, d, 0.0)],
        vec![[0, 1, 2]],
    );
    let r = subdivide(&tiny, &SubdivOptions::new(1.754278e-43), None).unwrap();
    assert!(
        r.report.output.longest_edge_over_lmax <= 1.0,
        "{}",
        r.report.output.longest_edge_over_lmax
    );
}

#[test]
fn only_degenerate_triangles_is_a_typed_error() {
    let m = Mesh::new(
        vec![Vec3::ZERO, Vec3::X, Vec3::Y],
        vec![[0, 0, 1], [1, 2, 2]],
    );
    assert!(matches!(
        subdivide(&m, &SubdivOptions::new(0.1), None),
        Err(SubdivError::AllDegenerate { triangles: 2 })
    ));
}
