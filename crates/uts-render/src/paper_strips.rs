//! The `paper` fast path fed by the decoder's vertex list
//! ([`uts_format::IndexedStrips`]: a block's vertices, one per strip
//! record, and three indices per triangle), the fused decode-and-draw of
//! a paper-profile block: [`crate::paper::draw_block`]'s passes without
//! its first step. The decoder already knows which vertices a strip
//! shares (the record's control bit), so the vertex list is not rebuilt
//! by comparing the corners of consecutive triangles, and the decoded
//! block is about 20 bytes a triangle (a vertex as an `x | y << 32` and a
//! `z` column entry, and an 8-byte index word, per record) instead of 36.
//!
//! Per block: stage 1 and the pointers of every listed vertex in one
//! [`crate::vertex_pass::run_cols`] run (SIMD), then every triangle's
//! outcome ([`crate::triangle_pass::run_indexed`], SIMD, corners gathered
//! from the vertex list's columns: 9 gathers per 8 triangles, of `x | y`,
//! `z` and the pointer word), 256 triangles at a time, then the hits and
//! splits one by one. Same frame-buffer writes and counters as
//! [`crate::paper::draw`] on the block's triangles
//! (`strips_equal_the_per_triangle_stages`, property-tested for the
//! AVX-512 and the portable builds). A block outside the scene box or too
//! large for the `i32` normals is expanded into triangles and drawn by
//! [`crate::paper::draw_block`].

use std::cell::RefCell;

use uts_format::{IndexedStrips, LatticeTriangle};

use crate::counters::Counters;
use crate::framebuffer::{depth_key_of, FrameBuffer};
use crate::normal_code;
use crate::options::{FaceCulling, Subdivision};
use crate::paper::{self, block_class, nearest_corner, split_vertex_of};
use crate::sierpinski;
use crate::transform::{LatticeBox, LatticeView};
use crate::triangle::plane_normal;
use crate::triangle_pass;
use crate::vertex_pass::{self, VertexCols};

/// Triangles per triangle pass.
const CHUNK: usize = 256;

/// Per-thread stage-1 columns, grown to the largest block's vertex count
/// and kept between blocks.
#[derive(Default)]
struct Cols {
    z: Vec<i64>,
    y: Vec<i64>,
    e: Vec<i64>,
    nz: Vec<i32>,
    ny: Vec<i32>,
    nzy: Vec<u64>,
}

impl Cols {
    fn grow(&mut self, n: usize) {
        if self.nzy.len() < n {
            self.z.resize(n, 0);
            self.y.resize(n, 0);
            self.e.resize(n, 0);
            self.nz.resize(n, 0);
            self.ny.resize(n, 0);
            self.nzy.resize(n, 0);
        }
    }
}

thread_local! {
    static COLS: RefCell<Cols> = RefCell::new(Cols::default());
    static TRIS: RefCell<Vec<LatticeTriangle>> = const { RefCell::new(Vec::new()) };
}

/// Draws a decoded block given as a vertex list and corner indices: the
/// same frame-buffer writes and counters as [`crate::paper::draw`] on each
/// of its triangles ([`IndexedStrips::triangle`]). `s.bbox_lsb` must be
/// the exact box of its vertices (the decoder checks it).
pub fn draw_strips(
    view: &LatticeView,
    fb: &FrameBuffer,
    s: &IndexedStrips,
    culling: FaceCulling,
    subdivision: Subdivision,
    c: &mut Counters,
) {
    let bbox = LatticeBox {
        min: s.bbox_lsb[0],
        max: s.bbox_lsb[1],
    };
    if s.corners().is_empty() {
        return;
    }
    if block_class(view, &bbox) != (true, true) {
        // Rare: the block path on its triangles (in the thread's buffer,
        // taken and put back).
        let mut t = TRIS.with(|t| t.take());
        t.clear();
        t.extend((0..s.corners().len()).map(|k| s.triangle(k)));
        paper::draw_block(view, fb, &t, &bbox, culling, subdivision, c);
        TRIS.with(|b| *b.borrow_mut() = t);
        return;
    }
    COLS.with(|cols| match cols.try_borrow_mut() {
        Ok(mut cols) => dispatch(&mut cols, view, fb, s, culling, subdivision, c),
        // Re-entered on this thread (cannot happen today): fresh columns.
        Err(_) => dispatch(&mut Cols::default(), view, fb, s, culling, subdivision, c),
    })
}

/// [`kernel`] compiled for AVX-512 (with BMI and LZCNT) where the CPU has
/// it, as [`crate::paper::draw_block`]'s kernel; the generic build
/// elsewhere. Same results either way.
fn dispatch(
    cols: &mut Cols,
    view: &LatticeView,
    fb: &FrameBuffer,
    s: &IndexedStrips,
    culling: FaceCulling,
    subdivision: Subdivision,
    c: &mut Counters,
) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu_features::has_avx512_bmi() {
            // SAFETY: the CPU has every feature `kernel_avx512` is compiled
            // for, checked just above.
            unsafe { kernel_avx512(cols, view, fb, s, culling, subdivision, c) };
            return;
        }
    }
    kernel(cols, view, fb, s, culling, subdivision, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw,bmi1,bmi2,lzcnt,popcnt")]
unsafe fn kernel_avx512(
    cols: &mut Cols,
    view: &LatticeView,
    fb: &FrameBuffer,
    s: &IndexedStrips,
    culling: FaceCulling,
    subdivision: Subdivision,
    c: &mut Counters,
) {
    kernel(cols, view, fb, s, culling, subdivision, c)
}

/// The passes over a block inside the scene box with small normals.
#[inline(always)]
fn kernel(
    cols: &mut Cols,
    view: &LatticeView,
    fb: &FrameBuffer,
    s: &IndexedStrips,
    culling: FaceCulling,
    subdivision: Subdivision,
    c: &mut Counters,
) {
    let cull_back = culling == FaceCulling::Back;
    let (qxy, qz) = (s.xy(), s.z());
    let n = qxy.len().min(qz.len());
    let (qxy, qz) = (&qxy[..n], &qz[..n]);
    cols.grow(n);
    let (z, y, e) = (&mut cols.z[..n], &mut cols.y[..n], &mut cols.e[..n]);
    let (nz, ny, nzy) = (&mut cols.nz[..n], &mut cols.ny[..n], &mut cols.nzy[..n]);
    // Stage 1 and the pointers of every vertex of the block.
    vertex_pass::run_cols::<true>(
        view,
        qxy,
        qz,
        VertexCols {
            z,
            y,
            e,
            nz,
            ny,
            nzy,
        },
    );
    let (z, y, e) = (&cols.z[..n], &cols.y[..n], &cols.e[..n]);
    let (nz, ny, nzy) = (&cols.nz[..n], &cols.ny[..n], &cols.nzy[..n]);
    let last = n - 1;
    let mut outcome = [0u8; CHUNK];
    let mut pending = [(0u32, 0u32, 0u32); CHUNK];
    // Per triangle of a pass in the decoder's layout, its hit's ray.
    let mut rays = [0u64; CHUNK];
    let seq = s.last_corner_is_triangle();
    for (ci, idx) in s.corners().chunks(CHUNK).enumerate() {
        let len = idx.len();
        let mut counts = [0u64; 8];
        let mut hits = [0u64; CHUNK / 64];
        if seq {
            // The decoder's layout: corner 2 of triangle `k` is vertex `k`.
            triangle_pass::run_indexed_seq(
                view,
                qxy,
                qz,
                idx,
                nzy,
                ci * CHUNK,
                cull_back,
                &mut outcome[..len],
                &mut counts,
                &mut hits,
                &mut rays[..len],
            );
        } else {
            triangle_pass::run_indexed(
                view,
                qxy,
                qz,
                idx,
                nzy,
                cull_back,
                &mut outcome[..len],
                &mut counts,
                &mut hits,
            );
        }
        c.degenerate += counts[triangle_pass::DEGENERATE as usize];
        c.back_culled += counts[triangle_pass::BACK as usize];
        c.near_culled += counts[triangle_pass::NEAR as usize];
        c.offscreen += counts[triangle_pass::OFFSCREEN as usize];
        c.missed += counts[triangle_pass::MISSED as usize];
        // The splits, and the hits' rays with their words prefetched, by
        // the pass's bit mask; then the hits' writes (an atomic minimum
        // waits for earlier memory operations, so without the prefetches
        // each write's cache miss would follow the last one's).
        let corner = |i: usize| [qxy[i] as u32 as i32, (qxy[i] >> 32) as u32 as i32, qz[i]];
        let mut n_hits = 0;
        for (wi, &word) in hits.iter().enumerate() {
            let mut bits = word;
            while bits != 0 {
                let k = wi * 64 + bits.trailing_zeros() as usize;
                bits &= bits - 1;
                if seq && outcome[k] != triangle_pass::SPLIT {
                    // The ray, from the pass.
                    let w = rays[k];
                    let (col, row) = (w as u32, (w >> 32) as u32);
                    fb.prefetch(col, row);
                    pending[n_hits] = (k as u32, col, row);
                    n_hits += 1;
                    continue;
                }
                let [ia, ib, ic, _] = idx[k].map(|i| (i as usize).min(last));
                if outcome[k] == triangle_pass::SPLIT {
                    let t = [corner(ia), corner(ib), corner(ic)];
                    let code = normal_code::encode_i64(plane_normal(&t));
                    let vp = |j: usize, i: usize| {
                        split_vertex_of(view, [z[i], y[i], e[i]], (nz[i], ny[i]), &t[j])
                    };
                    let v = [vp(0, ia), vp(1, ib), vp(2, ic)];
                    sierpinski::stages_2_to_4(view, fb, &v, code, 0, subdivision.max_depth, c);
                    continue;
                }
                let col = nz[ia].max(nz[ib]).max(nz[ic]) - 1;
                let row = ny[ia].max(ny[ib]).max(ny[ic]) - 1;
                fb.prefetch(col as u32, row as u32);
                pending[n_hits] = (k as u32, col as u32, row as u32);
                n_hits += 1;
            }
        }
        for &(k, col, row) in &pending[..n_hits] {
            let [ia, ib, ic, _] = idx[k as usize].map(|i| (i as usize).min(last));
            // The nearest corner read from the vertex list by its index
            // (not from a triangle just built on the stack: a load across
            // two fresh stores would wait for them).
            let im = [ia, ib, ic][nearest_corner(e[ia], e[ib], e[ic])];
            let key = depth_key_of(&view.relative(&corner(im)));
            fb.write_min_lazy(col, row, key, || {
                normal_code::encode_i64(plane_normal(&[corner(ia), corner(ib), corner(ic)]))
            });
        }
        // Counted once per pass, not per write (a counter in memory would
        // be loaded and stored again after every write's atomic).
        c.writes += n_hits as u64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use glam::DVec3;
    use proptest::prelude::*;
    use uts_format::Lattice;

    /// A random block: a random walk of vertices around `centre`, and
    /// triangles of three indices each, mostly strip-like (two indices of
    /// the previous triangle and the next vertex), sometimes any listed
    /// vertices (repeats included: degenerate triangles).
    fn block(seed: u64, n: usize, centre: [i32; 3], step: i32) -> (Vec<[i32; 3]>, Vec<[u16; 4]>) {
        let mut s = seed | 1;
        let mut rnd = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        };
        let mut p = centre;
        let mut pts = Vec::new();
        let mut walk = |rnd: &mut dyn FnMut() -> u64, pts: &mut Vec<[i32; 3]>| {
            for a in 0..3 {
                p[a] += (rnd() % (2 * step as u64 + 1)) as i32 - step;
            }
            pts.push(p);
            (pts.len() - 1) as u16
        };
        let mut corners = Vec::new();
        let mut cur = [0u16; 3];
        for k in 0..n {
            let r = rnd() % 16;
            cur = if k == 0 || r == 0 {
                [0; 3].map(|_| walk(&mut rnd, &mut pts))
            } else if r == 1 {
                [0; 3].map(|_| (rnd() % pts.len() as u64) as u16)
            } else if rnd() & 1 == 0 {
                [cur[2], cur[1], walk(&mut rnd, &mut pts)]
            } else {
                [cur[0], cur[2], walk(&mut rnd, &mut pts)]
            };
            corners.push([cur[0], cur[1], cur[2], 0]);
        }
        (pts, corners)
    }

    /// On the decoder's own blocks (a packed torus, whose layout lists
    /// triangle `k`'s corner 2 as vertex `k`, so the pass reads those
    /// corners in order), the strip path writes the same frame buffer and
    /// counts as stages 1-4 triangle by triangle, from outside, close up
    /// (splits) and inside, with both cullings and supersampling, in the
    /// AVX-512 and the portable builds.
    #[test]
    fn decoded_blocks_equal_the_per_triangle_stages() {
        use std::io::Cursor;
        use uts_format::pack::{pack_mesh, PackOptions};
        use uts_format::{IndexedReader, Profile, StripVisitor, Visited};
        let mesh = uts_mesh::procedural::torus(0.3, 0.1, 200, 60);
        let opts = PackOptions::new(0.02)
            .with_profile(Profile::Paper)
            .with_block_triangles(500);
        let (bytes, _, _) = pack_mesh(&mesh, &opts, Vec::new()).expect("packs");
        let mut ir = IndexedReader::open(Cursor::new(bytes.clone())).expect("opens");
        let lat = ir.header().lattice;
        let mut v = StripVisitor::new(&ir, Cursor::new(bytes)).expect("paper");
        let mut blocks = Vec::new();
        let mut all = Vec::new();
        for i in 0..ir.index().len() as u32 {
            let mut s = IndexedStrips::new();
            assert_eq!(v.block_unless(i, &mut s, |_, _| false), Visited::Decoded);
            assert!(s.last_corner_is_triangle());
            assert_eq!(s.triangles(), ir.block(i).expect("decodes").triangles);
            all.extend(s.triangles());
            blocks.push(s);
        }
        let scene = LatticeBox::around(&all).unwrap();
        let views = [
            ([0.2, 0.5, 0.9], [0.0; 3]),
            ([0.31, 0.05, 0.12], [0.3, 0.0, 0.0]),
            ([0.0, 0.0, 0.0], [1.0, 0.2, 0.0]),
        ];
        for (eye, look) in views {
            for k in [1u32, 4] {
                let cam = Camera::new(DVec3::from(eye), DVec3::from(look), DVec3::Y, 50.0, 96, 71);
                let grid = cam.ray_grid(k).expect("grid");
                let view = LatticeView::new(&grid, &lat, scene).expect("view");
                for culling in [FaceCulling::Back, FaceCulling::None] {
                    let sub = Subdivision { max_depth: 3 };
                    let run = |strips: bool| {
                        let fb = FrameBuffer::new(view.width as u32, view.height as u32);
                        let mut c = Counters::default();
                        for s in &blocks {
                            if strips {
                                draw_strips(&view, &fb, s, culling, sub, &mut c);
                            } else {
                                for t in s.triangles() {
                                    paper::draw(&view, &fb, &t, culling, sub, &mut c);
                                }
                            }
                        }
                        (fb.words(), c)
                    };
                    let want = run(false);
                    assert!(want.1.writes > 0);
                    assert_eq!(run(true), want, "{eye:?} ss{k} {culling:?}");
                    crate::cpu_features::force_portable(true);
                    let portable = run(true);
                    crate::cpu_features::force_portable(false);
                    assert_eq!(portable, want, "portable {eye:?} ss{k} {culling:?}");
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// The strip path writes the same frame buffer and counts the
        /// same outcomes as stages 1-4 triangle by triangle, for blocks
        /// seen from anywhere (inside, behind, across the near plane, off
        /// screen), small and large triangles, a scene box that cuts some
        /// vertices off, both cullings, supersampling, even and odd frame
        /// sizes, in the AVX-512 and the portable builds.
        #[test]
        fn strips_equal_the_per_triangle_stages(
            seed in any::<u64>(),
            eye in proptest::array::uniform3(-3.0f64..3.0),
            look in proptest::array::uniform3(-0.5f64..0.5),
            step in prop_oneof![Just(3), Just(40), Just(2000)],
            k in prop_oneof![Just(1u32), Just(2), Just(4)],
            cut in any::<bool>(),
            back in any::<bool>(),
            odd in (0u32..2, 0u32..2),
            snap in any::<bool>(),
            n in 1usize..1500,
        ) {
            let (eye, look) = if snap {
                ([0.0, 0.0, eye[2].abs().max(0.5).round()], [0.0; 3])
            } else {
                (eye, look)
            };
            let lat = Lattice::new(DVec3::ZERO, 1e-3);
            let (pts, corners) = block(seed, n, [0, 0, 0], step);
            let s = IndexedStrips::from_parts(pts, corners).expect("valid indices");
            let tris = s.triangles();
            let cam = Camera::new(DVec3::from(eye), DVec3::from(look), DVec3::Y, 50.0, 64 - odd.0, 48 - odd.1);
            let Ok(grid) = cam.ray_grid(k) else { return Ok(()) };
            let mut scene = LatticeBox::around(&tris).unwrap();
            if cut {
                scene.max[0] = (scene.min[0] + scene.max[0]) / 2;
            }
            let Ok(view) = LatticeView::new(&grid, &lat, scene) else { return Ok(()) };
            let culling = if back { FaceCulling::Back } else { FaceCulling::None };
            let sub = Subdivision { max_depth: 3 };
            let run = |how: u8| {
                let fb = FrameBuffer::new(view.width as u32, view.height as u32);
                let mut c = Counters::default();
                if how == 0 {
                    tris.iter().for_each(|t| paper::draw(&view, &fb, t, culling, sub, &mut c));
                } else {
                    draw_strips(&view, &fb, &s, culling, sub, &mut c);
                }
                (fb.words(), c)
            };
            let want = run(0);
            prop_assert_eq!(&run(1), &want);
            crate::cpu_features::force_portable(true);
            let portable = run(1);
            crate::cpu_features::force_portable(false);
            prop_assert_eq!(&portable, &want);
        }
    }
}
