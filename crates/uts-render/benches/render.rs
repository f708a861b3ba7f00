//! Triangles per second of `paper`, `exact` and the `reference` ray caster
//! on the same mesh and camera, at 1, 4 and 16 samples per pixel, on one
//! core and on all cores (rayon pools of 1 and N threads).
//!
//! Scene: the unit icosphere split `UTS_BENCH_LEVEL` times (default 9:
//! 5,242,880 triangles, edges <= 1.1 / 2^9 m) on a lattice of step
//! Lmax / 25, seen at 1024 x 768 with a 40 deg vertical fov from 3.27 m, so
//! the nearest triangles are about one pixel (the mesh is a UTS for this
//! view, Dmin = 2.27 m). Throughput is in input triangles (elements/s).
//! The reference is measured with the BVH prebuilt (static scene) and with
//! the build counted (a mesh that changes every frame).
//!
//! Run: `cargo bench -p uts-render` (about 9 minutes on the shared 2-core
//! machine; `UTS_BENCH_LEVEL=8` for a 1.3 M-triangle scene in a quarter of that).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use glam::DVec3;
use uts_format::{Lattice, LatticeTriangle};
use uts_render::quantize::quantize_mesh;
use uts_render::reference::Reference;
use uts_render::{
    Camera, LatticeBox, LatticeView, Method, RenderOptions, StreamRenderer, Supersample,
};

fn scene() -> (Lattice, Vec<LatticeTriangle>, Camera) {
    let level: u32 = std::env::var("UTS_BENCH_LEVEL")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(9);
    let mesh = uts_mesh::procedural::icosphere(level);
    let lmax = 1.1 / (1u64 << level) as f64;
    let (l, t) = quantize_mesh(&mesh, lmax / 25.0).expect("quantize");
    let cam = Camera::new(
        DVec3::new(0.0, 0.0, 3.27),
        DVec3::ZERO,
        DVec3::Y,
        40.0,
        1024,
        768,
    );
    (l, t, cam)
}

fn stream(
    cam: &Camera,
    l: &Lattice,
    scene: LatticeBox,
    t: &[LatticeTriangle],
    opts: RenderOptions,
) -> u64 {
    let mut r = StreamRenderer::new(cam, l, scene, opts).expect("frame");
    r.render_block(t, None);
    r.finish_words().1.samples_covered
}

fn bench(c: &mut Criterion) {
    let (l, t, cam) = scene();
    let box_ = LatticeBox::around(&t).expect("triangles");
    let all = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(2);
    let mut threads = vec![1];
    if all > 1 {
        threads.push(all);
    }
    let sss = [Supersample::X1, Supersample::X4, Supersample::X16];
    for &n in &threads {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .expect("pool");
        let mut g = c.benchmark_group(format!("{}M_tris/{n}_threads", t.len() / 1_000_000));
        g.throughput(Throughput::Elements(t.len() as u64));
        g.sample_size(10);
        g.warm_up_time(Duration::from_millis(500));
        g.measurement_time(Duration::from_secs(2));
        for m in [Method::Paper, Method::Exact] {
            for ss in sss {
                let opts = RenderOptions::default().with_method(m).with_supersample(ss);
                g.bench_function(format!("{}/ss{}", m.name(), ss.count()), |b| {
                    b.iter(|| pool.install(|| black_box(stream(&cam, &l, box_, &t, opts))))
                });
            }
        }
        let built = pool.install(|| Reference::build(&t));
        for ss in sss {
            if ss == Supersample::X16 && n == 1 {
                continue; // 12.6 M rays on one core: too slow for a bounded run
            }
            let grid = cam.ray_grid(ss.per_axis()).expect("grid");
            let view = LatticeView::new(&grid, &l, box_).expect("view");
            let near = grid.near_m / l.dl_m;
            g.bench_function(format!("reference_prebuilt/ss{}", ss.count()), |b| {
                b.iter(|| {
                    pool.install(|| {
                        black_box(
                            built
                                .trace(&grid, view.eye_lsb, near, Default::default())
                                .len(),
                        )
                    })
                })
            });
        }
        let opts = RenderOptions::default().with_method(Method::Reference);
        g.bench_function("reference_with_build/ss1", |b| {
            b.iter(|| pool.install(|| black_box(stream(&cam, &l, box_, &t, opts))))
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
