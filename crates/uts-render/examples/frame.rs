//! Renders the benchmark scene (benches/render.rs: unit icosphere split
//! LEVEL times, 1024 x 768, nearest triangles about a pixel) once per
//! method and prints the counters, the draw time, and the CPU time of the
//! whole frame (set-up, draw, decode): a harness for profilers, and a
//! per-core throughput that a loaded machine does not distort as much as
//! wall time.
//!
//! `cargo run --release -p uts-render --example frame -- [LEVEL] [METHOD] [SAMPLES] [REPEAT]`
//! (defaults: 9 paper 1 1).

use glam::DVec3;
use uts_render::quantize::quantize_mesh;
use uts_render::{render_triangles, Camera, Method, RenderOptions, Supersample};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let level: u32 = a.first().map(|s| s.parse()).transpose()?.unwrap_or(9);
    let method = match a.get(1).map(String::as_str).unwrap_or("paper") {
        "exact" => Method::Exact,
        "reference" => Method::Reference,
        _ => Method::Paper,
    };
    let ss = Supersample::from_count(a.get(2).map(|s| s.parse()).transpose()?.unwrap_or(1))
        .ok_or("samples: 1, 4 or 16")?;
    let repeat: u32 = a.get(3).map(|s| s.parse()).transpose()?.unwrap_or(1);
    let mesh = uts_mesh::procedural::icosphere(level);
    let lmax = 1.1 / (1u64 << level) as f64;
    let (l, t) = quantize_mesh(&mesh, lmax / 25.0)?;
    let cam = Camera::new(
        DVec3::new(0.0, 0.0, 3.27),
        DVec3::ZERO,
        DVec3::Y,
        40.0,
        1024,
        768,
    );
    for _ in 0..repeat {
        let cpu0 = cpu_s();
        let r = render_triangles(
            &cam,
            &l,
            &t,
            RenderOptions::default()
                .with_method(method)
                .with_supersample(ss),
        )?;
        let cpu = cpu_s() - cpu0;
        println!(
            "{} triangles, {} ss{}: draw {:.3} s wall ({:.1} M triangles/s), {:.2} s CPU for the whole frame ({:.1} M triangles per CPU-second), {} samples covered\n{:?}",
            t.len(),
            method.name(),
            ss.count(),
            r.stats.draw_s,
            t.len() as f64 / r.stats.draw_s / 1e6,
            cpu,
            t.len() as f64 / cpu / 1e6,
            r.stats.samples_covered,
            r.stats.counters
        );
        if method == Method::Reference {
            println!(
                "reference: BVH build {:.3} s, trace {:.3} s (wall)",
                r.stats.bvh_build_s, r.stats.trace_s
            );
        }
    }
    Ok(())
}

/// User + system CPU seconds of this process (Linux `/proc/self/stat`,
/// 10 ms ticks); 0 elsewhere.
fn cpu_s() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    let Some(rest) = s.rsplit(')').next() else {
        return 0.0;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (tick(11) + tick(12)) / 100.0
}
