//! Draw-stage throughput of a packed file, decoded into memory first (so
//! that decoding does not count): for profilers and for before/after
//! comparisons of the `paper` kernel on one core.
//!
//! `cargo run --release -p uts-render --example stream -- FILE.uts [SAMPLES] [REPEAT] [WIDTH HEIGHT]`
//!
//! Per repeat it prints, alternating so that machine load hits both alike:
//! - `kernel`: [`paper::draw_block`] on one thread over the triangles of the
//!   blocks that survive block culling;
//! - `per-triangle`: [`paper::draw`] called triangle by triangle over the
//!   same triangles (the straightforward form of stages 1-4);
//! - `renderer`: the [`StreamRenderer`] over every block, on rayon's pool
//!   (`RAYON_NUM_THREADS`), its draw stage's wall time and the CPU time of
//!   all threads during the frame.
//!
//! Both one-thread paths must leave identical frame buffers and counters
//! (checked). The camera is `uts render`'s default for a packed file.
//!
//! With `UTS_STREAM_KERNEL_ONLY=1` it runs the kernel once (for callgrind
//! or perf), then each kept block once and twice in a row (the second pass
//! reads the block from cache: the difference is the cost of cold data),
//! and counts how often consecutive triangles continue a strip.

use std::time::Instant;

use glam::DVec3;
use uts_format::{BlockReader, DecodedBlock, LatticeTriangle};
use uts_render::cull::{cull_block, BlockBounds, NormalCone};
use uts_render::framebuffer::FrameBuffer;
use uts_render::paper;
use uts_render::{
    Camera, Counters, LatticeBox, LatticeView, RenderOptions, StreamRenderer, Supersample,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let path = a
        .first()
        .ok_or("usage: stream FILE.uts [SAMPLES] [REPEAT] [W H]")?;
    let ss = Supersample::from_count(a.get(1).map(|s| s.parse()).transpose()?.unwrap_or(1))
        .ok_or("samples: 1, 4 or 16")?;
    let repeat: u32 = a.get(2).map(|s| s.parse()).transpose()?.unwrap_or(3);
    let w: u32 = a.get(3).map(|s| s.parse()).transpose()?.unwrap_or(1024);
    let h: u32 = a.get(4).map(|s| s.parse()).transpose()?.unwrap_or(768);

    let mut reader = BlockReader::open(std::io::BufReader::new(std::fs::File::open(path)?))?;
    let hd = reader.header().clone();
    let mut blocks: Vec<(Vec<LatticeTriangle>, BlockBounds)> = Vec::new();
    let mut b = DecodedBlock::empty();
    while reader.next_into(&mut b)? {
        blocks.push((
            b.triangles.clone(),
            BlockBounds {
                bbox: LatticeBox {
                    min: b.bbox_lsb[0],
                    max: b.bbox_lsb[1],
                },
                cone: Some(NormalCone {
                    axis: b.normal_cone.axis,
                    cos_half_angle: b.normal_cone.cos_half_angle,
                }),
            },
        ));
    }
    let streamed: usize = blocks.iter().map(|b| b.0.len()).sum();
    let side = hd.l_ts_m;
    let centre = DVec3::from(hd.lattice.origin_m) + DVec3::splat(0.5 * side);
    let radius = 0.5 * 3f64.sqrt() * side;
    let fov = 40.0f64;
    let dist = radius / (0.5 * fov.to_radians()).sin();
    let cam = Camera::new(
        centre + DVec3::new(0.25, 0.2, 1.0).normalize() * dist,
        centre,
        DVec3::Y,
        fov,
        w,
        h,
    );
    let max = hd.max_coordinate_lsb().min(i32::MAX as i64) as i32;
    let scene = LatticeBox {
        min: [0; 3],
        max: [max; 3],
    };
    let opts = RenderOptions::default().with_supersample(ss);
    let grid = cam.ray_grid(ss.per_axis())?;
    let view = LatticeView::new(&grid, &hd.lattice, scene)?;
    let kept: Vec<(&[LatticeTriangle], LatticeBox)> = blocks
        .iter()
        .filter(|(_, bb)| cull_block(&view, bb, true).is_none())
        .map(|(t, bb)| (t.as_slice(), bb.bbox))
        .collect();
    let drawn: usize = kept.iter().map(|t| t.0.len()).sum();
    println!(
        "{path}: {streamed} triangles in {} blocks, {drawn} after block culling, {w}x{h} ss{}",
        blocks.len(),
        ss.count()
    );
    if std::env::var_os("UTS_STREAM_KERNEL_ONLY").is_some() {
        // For instruction counters (callgrind): the kernel alone, once.
        let fb = FrameBuffer::new(grid.width, grid.height);
        let mut c = Counters::default();
        for (t, bb) in &kept {
            paper::draw_block(&view, &fb, t, bb, opts.culling, opts.subdivision, &mut c);
        }
        println!("{c:?}");
        for times in [1, 2, 1, 2] {
            let fb = FrameBuffer::new(grid.width, grid.height);
            let mut c = Counters::default();
            let t0 = Instant::now();
            let cpu0 = cpu_s();
            for (t, bb) in &kept {
                for _ in 0..times {
                    paper::draw_block(&view, &fb, t, bb, opts.culling, opts.subdivision, &mut c);
                }
            }
            println!(
                "each block x{times}: {:.1} ms, CPU {:.1} ms",
                1e3 * t0.elapsed().as_secs_f64(),
                1e3 * (cpu_s() - cpu0)
            );
        }
        let (mut bc, mut ca, mut other, mut shared_other) = (0, 0, 0, 0);
        for (t, _) in &kept {
            for w in t.windows(2) {
                let (p, q) = (w[0], w[1]);
                if q[0] == p[2] && q[1] == p[1] {
                    bc += 1
                } else if q[0] == p[0] && q[1] == p[2] {
                    ca += 1
                } else {
                    other += 1;
                    let n = q.iter().filter(|x| p.contains(x)).count();
                    if n == 2 {
                        shared_other += 1
                    }
                }
            }
        }
        println!("bc {bc} ca {ca} other {other} (sharing an edge {shared_other})");
        return Ok(());
    }
    for _ in 0..repeat {
        let t0 = Instant::now();
        let mut sum = 0i64;
        for (t, _) in &kept {
            for tri in t.iter() {
                sum = sum.wrapping_add(tri[0][0] as i64 ^ tri[1][1] as i64 ^ tri[2][2] as i64);
            }
        }
        println!(
            "read pass {:.1} ms ({sum})",
            1e3 * t0.elapsed().as_secs_f64()
        );
        let one = |fast: bool| {
            let fb = FrameBuffer::new(grid.width, grid.height);
            let mut c = Counters::default();
            let t0 = Instant::now();
            let cpu0 = cpu_s();
            for (t, bb) in &kept {
                if fast {
                    paper::draw_block(&view, &fb, t, bb, opts.culling, opts.subdivision, &mut c);
                } else {
                    for tri in t.iter() {
                        paper::draw(&view, &fb, tri, opts.culling, opts.subdivision, &mut c);
                    }
                }
            }
            let s = t0.elapsed().as_secs_f64();
            (s, cpu_s() - cpu0, fb.words(), c)
        };
        let (s_slow, cpu_slow, w_slow, c_slow) = one(false);
        let (s_fast, cpu_fast, w_fast, c_fast) = one(true);
        assert!(w_slow == w_fast, "frame buffers differ");
        assert_eq!(c_slow, c_fast, "counters differ");
        let cpu0 = cpu_s();
        let mut r = StreamRenderer::new(&cam, &hd.lattice, scene, opts)?;
        for (t, bb) in &blocks {
            r.render_block(t, Some(bb));
        }
        let out = r.finish();
        let cpu_r = cpu_s() - cpu0;
        let m = |s: f64| streamed as f64 / s / 1e6;
        println!(
            "per-triangle {:.1} ms ({:.1} M/s, {:.1} M/CPU-s) | kernel {:.1} ms ({:.1} M/s, {:.1} M/CPU-s) x{:.2} | renderer draw {:.1} ms ({:.1} M/s), frame CPU {:.1} ms ({:.1} M/CPU-s); writes {}, children {}",
            1e3 * s_slow,
            m(s_slow),
            m(cpu_slow),
            1e3 * s_fast,
            m(s_fast),
            m(cpu_fast),
            s_slow / s_fast,
            1e3 * out.stats.draw_s,
            m(out.stats.draw_s),
            1e3 * cpu_r,
            m(cpu_r),
            c_fast.writes,
            c_fast.children,
        );
    }
    Ok(())
}

/// CPU seconds of all threads of this process so far (the process CPU
/// clock, [`uts_mesh::cpu_clock::process_cpu_s`]); 0 where there is none.
fn cpu_s() -> f64 {
    uts_mesh::cpu_clock::process_cpu_s().unwrap_or(0.0)
}
