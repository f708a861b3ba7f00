//! Dynamic-mesh demo: a travelling wave on a subdivided sphere, re-snapped
//! to the lattice every frame and rendered by streaming (no acceleration
//! structure to rebuild), written as a PNG sequence with frame times.
//!
//! `cargo run --release -p uts-render --example wave -- OUT_DIR [FRAMES] [LEVEL]`
//! (defaults: 8 frames, icosphere level 7 = 327,680 triangles, 640 x 480).
//! Prints, per frame, the deformation + snapping time and the render time,
//! beside the time the reference ray caster needs for the same frame with
//! its BVH rebuilt (the cost a classic ray tracer pays for a changing mesh).

use std::f32::consts::TAU;
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;
use std::time::Instant;

use glam::DVec3;
use uts_format::Lattice;
use uts_render::image_out::write_rgb_png;
use uts_render::shade::shade;
use uts_render::{render_triangles, Camera, Method, RenderOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().ok_or("usage: wave OUT_DIR [FRAMES] [LEVEL]")?);
    let frames: u32 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(8);
    let level: u32 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(7);
    std::fs::create_dir_all(&out)?;
    let base = uts_mesh::procedural::icosphere(level);
    let lmax = 1.1 / (1u64 << level) as f64;
    // A fixed lattice big enough for the deformed sphere (radius <= 1.15 m).
    let lattice = Lattice::new(DVec3::splat(-1.2), lmax / 25.0);
    let cam = Camera::new(
        DVec3::new(0.0, 0.6, 3.4),
        DVec3::ZERO,
        DVec3::Y,
        40.0,
        640,
        480,
    );
    println!("frame,deform_and_snap_s,paper_render_s,reference_build_and_trace_s");
    for f in 0..frames {
        let t0 = Instant::now();
        let phase = TAU * f as f32 / frames.max(1) as f32;
        let tris: Vec<_> = base
            .triangles
            .iter()
            .map(|t| {
                t.map(|i| {
                    let p = base.positions[i as usize];
                    let r = 1.0 + 0.12 * (6.0 * p.y - phase).sin() * (1.0 - p.y * p.y);
                    lattice.quantize(p * r)
                })
            })
            .collect();
        let deform_s = t0.elapsed().as_secs_f64();
        let paper = render_triangles(&cam, &lattice, &tris, RenderOptions::default())?;
        let reference = render_triangles(
            &cam,
            &lattice,
            &tris,
            RenderOptions::default().with_method(Method::Reference),
        )?;
        let img = shade(&paper.frame, &paper.grid);
        write_rgb_png(
            BufWriter::new(File::create(out.join(format!("wave_{f:03}.png")))?),
            &img,
        )?;
        println!(
            "{f},{deform_s:.4},{:.4},{:.4}",
            paper.stats.draw_s, reference.stats.draw_s
        );
    }
    Ok(())
}
