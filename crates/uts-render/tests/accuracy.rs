//! Accuracy and failure-case tests of the three methods on procedural
//! meshes, each against the reference ray caster at the same camera.
//! Every test prints its figures (run with `--nocapture` to see them).

use glam::{DVec3, Vec3};
use uts_format::{IndexedStrips, Lattice, LatticeTriangle};
use uts_mesh::{procedural, Mesh};
use uts_render::quantize::quantize_mesh;
use uts_render::{
    compare, render_triangles, Accuracy, BlockBounds, Camera, FaceCulling, FetchBuffers, Fetched,
    LatticeBox, Method, NormalCone, RenderOptions, Rendered, StreamRenderer, Supersample,
};

const W: u32 = 160;
const H: u32 = 120;
const FOV: f64 = 40.0;

/// Focal length in pixels of the test camera.
fn focal_px() -> f64 {
    0.5 * H as f64 / (0.5 * FOV.to_radians()).tan()
}

/// Unit icosphere, `level` splits, on a lattice of step `lmax / 25`.
fn sphere(level: u32) -> (Mesh, Lattice, Vec<LatticeTriangle>) {
    let m = procedural::icosphere(level);
    let lmax = 1.1 / (1u32 << level) as f64;
    let (l, t) = quantize_mesh(&m, lmax / 25.0).unwrap();
    (m, l, t)
}

fn camera_at(dist: f64) -> Camera {
    Camera::new(DVec3::new(0.3, 0.2, dist), DVec3::ZERO, DVec3::Y, FOV, W, H)
}

fn run(cam: &Camera, l: &Lattice, t: &[LatticeTriangle], opts: RenderOptions) -> Rendered {
    render_triangles(cam, l, t, opts).unwrap()
}

fn against_reference(
    name: &str,
    cam: &Camera,
    l: &Lattice,
    t: &[LatticeTriangle],
    opts: RenderOptions,
) -> (Accuracy, Rendered) {
    let m = run(cam, l, t, opts);
    let r = run(cam, l, t, opts.with_method(Method::Reference));
    let a = compare(&m.frame, &r.frame, &m.grid);
    eprintln!("{name}: {a:?}\n  counters {:?}", m.stats.counters);
    (a, m)
}

#[test]
fn exact_leaves_no_holes_inside_the_silhouette_of_a_uts_sphere() {
    // Level 6: edges <= 1.1/64 = 0.0172 m; the nearest point is ~2.6 m away,
    // where a pixel is 2.6 / 165 = 0.016 m: triangles about a pixel.
    let (_, l, t) = sphere(6);
    let cam = camera_at(3.6);
    for ss in [Supersample::X1, Supersample::X4] {
        let (a, _) = against_reference(
            "exact",
            &cam,
            &l,
            &t,
            RenderOptions::default()
                .with_method(Method::Exact)
                .with_supersample(ss),
        );
        assert_eq!(a.interior_holes, 0, "{a:?}");
        assert!(a.hole_share < 0.01 && a.spill_share < 0.01, "{a:?}");
        assert!(a.depth_rel_median < 1e-5, "{a:?}");
        assert!(a.normal_deg_median < 0.1, "{a:?}");
        assert!(a.within_half_alpha_share > 0.999, "{a:?}");
    }
}

#[test]
fn paper_on_a_uts_sphere_at_dmin_matches_the_reference_closely() {
    let (_, l, t) = sphere(6);
    let cam = camera_at(3.6);
    let (a, m) = against_reference("paper ss1", &cam, &l, &t, RenderOptions::default());
    assert_eq!(a.interior_holes, 0, "{a:?}");
    assert!(a.hole_share < 0.01, "{a:?}");
    assert!(a.spill_share < 0.03, "{a:?}");
    // The hit sits at the nearest vertex: error up to a triangle, ~1/165 of the distance.
    assert!(a.depth_rel_median < 1.0 / focal_px(), "{a:?}");
    assert!(
        a.depth_rel_median > 0.0,
        "paper puts hits at vertex distances, not on the plane"
    );
    assert!(a.normal_deg_median < 5.0, "{a:?}");
    assert!(m.stats.counters.writes > 0);
}

#[test]
fn paper_without_subdivision_leaves_holes_that_sierpinski_repairs() {
    // Twice as close as the mesh is made for: triangles up to ~2 pixels.
    let (_, l, t) = sphere(6);
    let cam = camera_at(2.3);
    let bare = RenderOptions::default().with_max_depth(0);
    let (a0, m0) = against_reference("paper depth 0 at 0.5 Dmin", &cam, &l, &t, bare);
    let (a1, m1) = against_reference(
        "paper subdivided at 0.5 Dmin",
        &cam,
        &l,
        &t,
        RenderOptions::default(),
    );
    assert!(a0.interior_holes > 0, "{a0:?}");
    assert_eq!(m0.stats.counters.children, 0);
    assert!(m0.stats.counters.capped > 0);
    assert!(m1.stats.counters.children > 0);
    assert_eq!(m1.stats.counters.capped, 0);
    assert!(
        a1.interior_holes * 20 < a0.interior_holes.max(20),
        "{a0:?} {a1:?}"
    );
}

#[test]
fn supersampling_subdivides_and_keeps_the_silhouette_closed() {
    let (_, l, t) = sphere(6);
    let cam = camera_at(3.6);
    let mut children = 0;
    for ss in [Supersample::X4, Supersample::X16] {
        let (a, m) = against_reference(
            &format!("paper {ss:?}"),
            &cam,
            &l,
            &t,
            RenderOptions::default().with_supersample(ss),
        );
        assert!(a.interior_hole_share < 1e-3, "{a:?}");
        assert!(
            m.stats.counters.children > children,
            "more samples need more children"
        );
        children = m.stats.counters.children;
    }
}

/// A square of side `s` m at depth `z`, as two triangles facing +z.
fn quad(s: f32, z: f32) -> Mesh {
    let h = 0.5 * s;
    Mesh::new(
        vec![
            Vec3::new(-h, -h, z),
            Vec3::new(h, -h, z),
            Vec3::new(h, h, z),
            Vec3::new(-h, h, z),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    )
}

#[test]
fn triangles_much_larger_than_a_pixel() {
    // Two triangles covering about 100 x 100 pixels.
    let (l, t) = quantize_mesh(&quad(1.0, 0.0), 1e-3).unwrap();
    let cam = Camera::new(
        DVec3::new(0.0, 0.0, 1.0 * focal_px() / 100.0),
        DVec3::ZERO,
        DVec3::Y,
        FOV,
        W,
        H,
    );
    let (ex, _) = against_reference(
        "exact big quad",
        &cam,
        &l,
        &t,
        RenderOptions::default().with_method(Method::Exact),
    );
    assert_eq!(ex.interior_holes, 0);
    assert!(ex.reference_covered > 9000, "{ex:?}");
    // The article's stages alone: one ray per triangle.
    let (bare, mb) = against_reference(
        "paper depth 0 big quad",
        &cam,
        &l,
        &t,
        RenderOptions::default().with_max_depth(0),
    );
    assert!(mb.stats.samples_covered <= 2);
    assert!(bare.hole_share > 0.99);
    // What uts does: subdivide on the fly up to the depth cap.
    let (sub, ms) = against_reference(
        "paper subdivided big quad",
        &cam,
        &l,
        &t,
        RenderOptions::default(),
    );
    assert!(sub.interior_hole_share < 1e-3, "{sub:?}");
    assert!(ms.stats.counters.children > 1000);
    // A cap too low for the size is counted, not hidden.
    let capped = run(&cam, &l, &t, RenderOptions::default().with_max_depth(3));
    assert!(capped.stats.counters.capped > 0);
}

#[test]
fn triangles_behind_the_eye_and_across_the_near_plane() {
    // A quad behind the eye: nothing drawn by any method, counted as near-culled.
    let (l, t) = quantize_mesh(&quad(1.0, 2.0), 1e-3).unwrap();
    let cam = Camera::new(
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::Y,
        FOV,
        W,
        H,
    );
    for m in [Method::Paper, Method::Exact, Method::Reference] {
        let r = run(
            &cam,
            &l,
            &t,
            RenderOptions::default()
                .with_method(m)
                .with_culling(FaceCulling::None),
        );
        assert_eq!(r.stats.samples_covered, 0, "{m:?}");
    }
    let p = run(
        &cam,
        &l,
        &t,
        RenderOptions::default().with_culling(FaceCulling::None),
    );
    assert_eq!(p.stats.counters.near_culled, 2);
    // A long floor strip crossing the near plane: the streaming methods drop
    // the triangles that cross it (counted), the reference draws their
    // visible part: the difference shows as holes near the bottom edge.
    let floor = Mesh::new(
        vec![
            Vec3::new(-1.0, -0.3, 2.0),
            Vec3::new(1.0, -0.3, 2.0),
            Vec3::new(1.0, -0.3, -3.0),
            Vec3::new(-1.0, -0.3, -3.0),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
    );
    let (l, t) = quantize_mesh(&floor, 1e-3).unwrap();
    let (a, m) = against_reference(
        "exact floor across near plane",
        &cam,
        &l,
        &t,
        RenderOptions::default().with_method(Method::Exact),
    );
    assert_eq!(m.stats.counters.near_culled, 2);
    assert!(a.hole_share > 0.99, "{a:?}");
}

#[test]
fn grazing_angles() {
    // A fine grid seen nearly edge-on (the eye 0.02 m above a 2 m plane).
    let g = procedural::grid(200, 200, 0.01);
    let (l, t) = quantize_mesh(&g, 1e-4).unwrap();
    let b = g.bounds();
    let c = b.center_m();
    let cam = Camera::new(c + DVec3::new(0.0, -1.6, 0.05), c, DVec3::Z, FOV, W, H);
    let opts = RenderOptions::default().with_culling(FaceCulling::None);
    let (ex, _) = against_reference(
        "exact grazing",
        &cam,
        &l,
        &t,
        opts.with_method(Method::Exact),
    );
    assert_eq!(ex.interior_holes, 0, "{ex:?}");
    let (pa, _) = against_reference("paper grazing", &cam, &l, &t, opts);
    assert!(pa.reference_covered > 0);
    assert!(pa.interior_hole_share < 0.01, "{pa:?}");
}

#[test]
fn objects_crossing_the_screen_border() {
    let (_, l, t) = sphere(6);
    let cam = Camera::new(
        DVec3::new(0.0, 0.0, 3.6),
        DVec3::new(0.9, 0.6, 0.0),
        DVec3::Y,
        FOV,
        W,
        H,
    );
    let (ex, m) = against_reference(
        "exact border",
        &cam,
        &l,
        &t,
        RenderOptions::default().with_method(Method::Exact),
    );
    assert_eq!(ex.interior_holes, 0);
    assert!(m.stats.counters.offscreen > 0);
    let (pa, mp) = against_reference("paper border", &cam, &l, &t, RenderOptions::default());
    assert!(pa.interior_hole_share < 1e-3, "{pa:?}");
    assert!(mp.stats.counters.offscreen > 0);
}

#[test]
fn an_empty_stream_gives_a_background_frame() {
    let l = Lattice::new(DVec3::ZERO, 1e-3);
    let cam = camera_at(3.0);
    for m in [Method::Paper, Method::Exact, Method::Reference] {
        let r = run(&cam, &l, &[], RenderOptions::default().with_method(m));
        assert_eq!(r.stats.samples_covered, 0);
        assert_eq!(r.stats.counters.triangles, 0);
        let img = uts_render::shade::shade(&r.frame, &r.grid);
        assert!(img
            .rgb
            .chunks(3)
            .all(|p| p == uts_render::shade::BACKGROUND));
    }
}

#[test]
fn a_camera_inside_the_object() {
    let (_, l, t) = sphere(5);
    let cam = Camera::new(
        DVec3::new(0.1, 0.0, 0.2),
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::Y,
        FOV,
        W,
        H,
    );
    // Seen from inside a closed surface every triangle faces away: back-face
    // culling (the default) leaves the frame empty.
    let r = run(&cam, &l, &t, RenderOptions::default());
    assert_eq!(r.stats.samples_covered, 0);
    assert!(r.stats.counters.back_culled > 0);
    // Drawing both sides shows the inside wall, all over the screen.
    for m in [Method::Exact, Method::Paper] {
        let (a, r) = against_reference(
            "inside",
            &cam,
            &l,
            &t,
            RenderOptions::default()
                .with_method(m)
                .with_culling(FaceCulling::None),
        );
        assert_eq!(a.reference_covered, (W * H) as u64);
        assert!(a.hole_share < 1e-3, "{m:?} {a:?}");
        // The half of the sphere behind the eye is dropped at the near plane.
        assert!(r.stats.counters.near_culled > 0);
    }
}

#[test]
fn output_does_not_depend_on_block_boundaries() {
    let (_, l, t) = sphere(5);
    let cam = camera_at(3.0);
    for m in [Method::Paper, Method::Exact] {
        let opts = RenderOptions::default()
            .with_method(m)
            .with_supersample(Supersample::X4);
        let whole = run(&cam, &l, &t, opts);
        let scene = LatticeBox::around(&t).unwrap();
        let mut s = StreamRenderer::new(&cam, &l, scene, opts).unwrap();
        for chunk in t.chunks(777) {
            s.render_block(chunk, None);
        }
        let blocks = s.finish();
        assert_eq!(whole.frame, blocks.frame, "{m:?}");
        assert_eq!(whole.stats.counters, blocks.stats.counters);
    }
}

#[test]
fn blocks_outside_the_view_or_facing_away_are_culled_whole() {
    let (_, l, t) = sphere(4);
    let cam = camera_at(3.0);
    let scene = LatticeBox::around(&t).unwrap();
    let mut s = StreamRenderer::new(&cam, &l, scene, RenderOptions::default()).unwrap();
    // A block of the far hemisphere with its normal cone: faces away.
    let far: Vec<LatticeTriangle> = t
        .iter()
        .filter(|tri| tri.iter().all(|q| l.dequantize(*q).z < -0.9))
        .copied()
        .collect();
    assert!(!far.is_empty());
    let b = BlockBounds {
        bbox: LatticeBox::around(&far).unwrap(),
        cone: Some(NormalCone {
            axis: [0.0, 0.0, -1.0],
            cos_half_angle: 0.8,
        }),
    };
    s.render_block(&far, Some(&b));
    // A block behind the eye: outside the view.
    let beh = BlockBounds {
        bbox: LatticeBox {
            min: [0, 0, l.quantize(Vec3::new(0.0, 0.0, 3.5))[2]],
            max: [10, 10, l.quantize(Vec3::new(0.0, 0.0, 3.6))[2]],
        },
        cone: None,
    };
    s.render_block(&[], Some(&beh));
    // The whole sphere with a box that holds it: drawn.
    s.render_block(
        &t,
        Some(&BlockBounds {
            bbox: scene,
            cone: None,
        }),
    );
    let r = s.finish();
    assert_eq!(r.stats.blocks, 3);
    assert_eq!(r.stats.blocks_culled_facing, 1);
    assert_eq!(r.stats.blocks_culled_view, 1);
    assert_eq!(r.stats.counters.triangles, t.len() as u64);
}

#[test]
fn parallel_decode_and_draw_equals_the_sequential_stream() {
    // Blocks with their boxes and normal cones, drawn by `render_parallel`
    // on pools of 1 and 3 threads, in a shuffled fetch order, decoding
    // every block or skipping those `keep` rejects, against `render_block`
    // in order: the same frame and counters.
    let (_, l, t) = sphere(5);
    let cam = camera_at(3.0);
    let blocks: Vec<(Vec<LatticeTriangle>, BlockBounds)> = t
        .chunks(500)
        .map(|c| {
            let (axis_q, cos_q) = uts_format::normal_cone::cone_of(c);
            let cone = uts_format::NormalCone::from_stored(axis_q, cos_q);
            (
                c.to_vec(),
                BlockBounds {
                    bbox: LatticeBox::around(c).unwrap(),
                    cone: Some(NormalCone {
                        axis: cone.axis,
                        cos_half_angle: cone.cos_half_angle,
                    }),
                },
            )
        })
        .collect();
    let scene = LatticeBox::around(&t).unwrap();
    for m in [Method::Paper, Method::Exact] {
        for ss in [Supersample::X1, Supersample::X16] {
            let opts = RenderOptions::default().with_method(m).with_supersample(ss);
            let mut s = StreamRenderer::new(&cam, &l, scene, opts).unwrap();
            for (tris, b) in &blocks {
                s.render_block(tris, Some(b));
            }
            let want = s.finish();
            assert!(want.stats.blocks_culled_facing > 0);
            for (threads, skip) in [(1, false), (3, false), (1, true), (3, true)] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let got = pool.install(|| {
                    let mut p = StreamRenderer::new(&cam, &l, scene, opts).unwrap();
                    let n = blocks.len();
                    p.render_parallel(
                        n,
                        || Ok::<(), ()>(()),
                        |_, i, out: &mut FetchBuffers, keep: &dyn Fn(&BlockBounds) -> bool| {
                            let (tris, b) = &blocks[(i * 7) % n];
                            if skip && !keep(b) {
                                return Ok(Fetched::Culled(*b, tris.len() as u64));
                            }
                            if i % 2 == 1 {
                                // Every other block as a vertex list and
                                // corner indices (three per triangle).
                                let pts = tris.iter().flatten().copied();
                                let corners = (0..tris.len() as u16)
                                    .map(|k| [3 * k, 3 * k + 1, 3 * k + 2, 0]);
                                out.strips =
                                    IndexedStrips::from_parts(pts.collect(), corners.collect())
                                        .expect("valid indices");
                                out.strips.bbox_lsb = [b.bbox.min, b.bbox.max];
                                return Ok(Fetched::Strips(*b));
                            }
                            out.triangles.clear();
                            out.triangles.extend_from_slice(tris);
                            Ok(Fetched::Decoded(Some(*b)))
                        },
                    )
                    .unwrap();
                    p.finish()
                });
                assert_eq!(got.frame, want.frame, "{m:?} {ss:?} {threads} {skip}");
                assert_eq!(got.stats.counters, want.stats.counters);
                assert_eq!(got.stats.triangles_streamed, want.stats.triangles_streamed);
                assert_eq!(
                    got.stats.blocks_culled_facing,
                    want.stats.blocks_culled_facing
                );
                assert_eq!(got.stats.blocks_culled_view, want.stats.blocks_culled_view);
                assert_eq!(got.stats.blocks, want.stats.blocks);
                assert!(got.stats.counters.writes > 0);
            }
        }
    }
}
