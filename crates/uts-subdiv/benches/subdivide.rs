//! Throughput of the adaptive subdivision on procedural meshes
//! (`cargo bench -p uts-subdiv`): output triangles per second for every
//! scheme, the linear scheme being the in-run baseline. The comparison with
//! MeshLab on the shared models is `scripts/bench_subdiv_meshlab.py`.

use std::time::Instant;

use uts_mesh::procedural;
use uts_subdiv::{subdivide, Scheme, SubdivOptions};

fn main() {
    let meshes = [
        ("icosphere(2)", procedural::icosphere(2), 0.004),
        ("torus 48x24", procedural::torus(1.0, 0.3, 48, 24), 0.004),
    ];
    for (name, mesh, lmax) in &meshes {
        let mut base = None;
        for scheme in [
            Scheme::Linear,
            Scheme::Pn,
            Scheme::PnAen,
            Scheme::Phong,
            Scheme::Arc,
        ] {
            let opts = SubdivOptions::new(*lmax).with_scheme(scheme);
            let t = Instant::now();
            let r = subdivide(mesh, &opts, None).expect("subdivides");
            let s = t.elapsed().as_secs_f64();
            let rate = r.report.output_triangles as f64 / s;
            let b = *base.get_or_insert(rate);
            println!(
                "{name:14} {scheme:7} {:>9} triangles {:7.3} s {:6.2} M tri/s ({:.2}x linear), ratio to ideal {:.3}",
                r.report.output_triangles,
                s,
                rate / 1e6,
                rate / b,
                r.report.output.ratio_to_ideal
            );
        }
    }
}
