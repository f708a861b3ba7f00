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
//! [`crate::vertex_pass::run_cols`] run (SIMD; in the decoder's layout
//! [`crate::vertex_pass::run_lean`], which keeps only `e'`, the pointer
//! words and each point packed relative to the block's box in one word,
//! so that the block's columns stay in L1), then every triangle's outcome
//! ([`crate::triangle_pass::run_indexed`], SIMD, corners gathered from the
//! vertex list's columns: 9 gathers per 8 triangles, of `x | y`, `z` and
//! the pointer word; in the decoder's layout corner 2 in order and one
//! gather for a corner's packed point,
//! [`crate::triangle_pass::run_indexed_seq`], 4 gathers), 512 triangles at
//! a time, then the splits one by one and the hits: in the decoder's
//! layout their corners copied into columns and every hit's frame-buffer
//! word made at once ([`crate::hit_pass`], SIMD), then the writes
//! (otherwise each hit one by one). Same frame-buffer writes and counters as
//! [`crate::paper::draw`] on the block's triangles
//! (`strips_equal_the_per_triangle_stages`, property-tested for the
//! AVX-512 and the portable builds). A block outside the scene box or too
//! large for the `i32` normals is expanded into triangles and drawn by
//! [`crate::paper::draw_block`].

use std::cell::RefCell;

use uts_format::{IndexedStrips, LatticeTriangle};

use crate::counters::Counters;
use crate::framebuffer::{depth_key_of, FrameBuffer};
use crate::hit_pass;
use crate::normal_code;
use crate::options::{FaceCulling, Subdivision};
use crate::paper::{self, block_class, nearest_corner, split_vertex_of};
use crate::sierpinski::{self, Vp};
use crate::transform::{LatticeBox, LatticeView};
use crate::triangle::plane_normal;
use crate::triangle_pass;
use crate::vertex_pass::{self, VertexCols};

/// Triangles per triangle pass.
const CHUNK: usize = 512;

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
    pk: Vec<u64>,
    /// A pass's hits' corners and words (made on the first block).
    hits: Option<Box<HitCols>>,
}

/// A pass's hits' corners ([`hit_pass::HitCorners`]) and words.
struct HitCols {
    xy: [[u64; CHUNK]; 3],
    z: [[i32; CHUNK]; 3],
    e: [[i64; CHUNK]; 3],
    word: [u64; CHUNK],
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
            self.pk.resize(n, 0);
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
    let seq = s.last_corner_is_triangle();
    // Stage 1 and the pointers of every vertex of the block: in the
    // decoder's layout only the columns its passes read (`e'` and the
    // pointer words; splits take the exact stage 1 instead), else all.
    if seq {
        vertex_pass::run_lean(view, qxy, qz, s.bbox_lsb[0], e, nzy, &mut cols.pk[..n]);
    } else {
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
    }
    let (z, y, e) = (&cols.z[..n], &cols.y[..n], &cols.e[..n]);
    let (nz, ny, nzy) = (&cols.nz[..n], &cols.ny[..n], &cols.nzy[..n]);
    let hc: &mut HitCols = cols.hits.get_or_insert_with(|| {
        Box::new(HitCols {
            xy: [[0; CHUNK]; 3],
            z: [[0; CHUNK]; 3],
            e: [[0; CHUNK]; 3],
            word: [0; CHUNK],
        })
    });
    let last = n - 1;
    let mut outcome = [0u8; CHUNK];
    let mut pending = [(0u32, 0u32, 0u32); CHUNK];
    // Per triangle of a pass in the decoder's layout, its hit's ray.
    let mut rays = [0u64; CHUNK];
    for (ci, idx) in s.corners().chunks(CHUNK).enumerate() {
        let len = idx.len();
        let mut counts = [0u64; 8];
        let mut hits = [0u64; CHUNK / 64];
        if seq {
            // The decoder's layout: corner 2 of triangle `k` is vertex `k`.
            triangle_pass::run_indexed_seq(
                view,
                &cols.pk[..n],
                s.bbox_lsb[0],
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
                let [ia, ib, ic, _] = idx[k].map(|i| (i as usize).min(last));
                if seq && outcome[k] != triangle_pass::SPLIT {
                    // The ray, from the pass, and the corners for the
                    // hits' words.
                    let w = rays[k];
                    let (col, row) = (w as u32, (w >> 32) as u32);
                    fb.prefetch(col, row);
                    // (`n_hits <= k < CHUNK`: the mask is no change.)
                    let j = n_hits & (CHUNK - 1);
                    for (c, i) in [ia, ib, ic].into_iter().enumerate() {
                        hc.xy[c][j] = qxy[i];
                        hc.z[c][j] = qz[i];
                        hc.e[c][j] = e[i];
                    }
                    pending[j] = (k as u32, col, row);
                    n_hits += 1;
                    continue;
                }
                if outcome[k] == triangle_pass::SPLIT {
                    let t = [corner(ia), corner(ib), corner(ic)];
                    let code = normal_code::encode_i64(plane_normal(&t));
                    // From the vertex pass's columns, or (in the decoder's
                    // layout, which keeps no `z'`, `y'`) from the exact
                    // stage 1: the same values.
                    let vp = |j: usize, i: usize| {
                        if seq {
                            Vp::new(view, view.vertex(&t[j]))
                        } else {
                            split_vertex_of(view, [z[i], y[i], e[i]], (nz[i], ny[i]), &t[j])
                        }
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
        if seq {
            // Every hit's word at once (SIMD), then the writes; a word 0
            // (offsets too large for the `u64` key) the slow way.
            let corners = hit_pass::HitCorners {
                xy: [
                    &hc.xy[0][..n_hits],
                    &hc.xy[1][..n_hits],
                    &hc.xy[2][..n_hits],
                ],
                z: [&hc.z[0][..n_hits], &hc.z[1][..n_hits], &hc.z[2][..n_hits]],
                e: [&hc.e[0][..n_hits], &hc.e[1][..n_hits], &hc.e[2][..n_hits]],
            };
            let words = &mut hc.word[..n_hits];
            hit_pass::run(view, &corners, words);
            for (&(k, col, row), &word) in pending[..n_hits].iter().zip(words.iter()) {
                if word != 0 {
                    fb.write_min(col, row, word);
                } else {
                    write_slow(view, fb, idx[k as usize], qxy, qz, e, col, row);
                }
            }
            c.writes += n_hits as u64;
            continue;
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

/// One hit's write from its corner indices (the per-hit form of
/// [`hit_pass`]'s words).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn write_slow(
    view: &LatticeView,
    fb: &FrameBuffer,
    idx: [u16; 4],
    qxy: &[u64],
    qz: &[i32],
    e: &[i64],
    col: u32,
    row: u32,
) {
    let last = qxy.len().min(qz.len()).min(e.len()).saturating_sub(1);
    let corner = |i: usize| [qxy[i] as u32 as i32, (qxy[i] >> 32) as u32 as i32, qz[i]];
    let [ia, ib, ic, _] = idx.map(|i| (i as usize).min(last));
    let im = [ia, ib, ic][nearest_corner(e[ia], e[ib], e[ic])];
    let key = depth_key_of(&view.relative(&corner(im)));
    fb.write_min_lazy(col, row, key, || {
        normal_code::encode_i64(plane_normal(&[corner(ia), corner(ib), corner(ic)]))
    });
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
        let mut w = crate::test_walk::Walk::new(seed, centre, step);
        let mut pts = Vec::new();
        let walk = |w: &mut crate::test_walk::Walk, pts: &mut Vec<[i32; 3]>| {
            pts.push(w.next_point());
            (pts.len() - 1) as u16
        };
        let mut corners = Vec::new();
        let mut cur = [0u16; 3];
        for k in 0..n {
            let r = w.rnd() % 16;
            cur = if k == 0 || r == 0 {
                [0; 3].map(|_| walk(&mut w, &mut pts))
            } else if r == 1 {
                [0; 3].map(|_| (w.rnd() % pts.len() as u64) as u16)
            } else if w.rnd() & 1 == 0 {
                [cur[2], cur[1], walk(&mut w, &mut pts)]
            } else {
                [cur[0], cur[2], walk(&mut w, &mut pts)]
            };
            corners.push([cur[0], cur[1], cur[2], 0]);
        }
        (pts, corners)
    }

    /// A random block in the decoder's layout: triangle `k`'s corner 2 is
    /// vertex `k` (a step of a random walk), a strip's base adds its first
    /// two corners after the `n` of those, and a triangle continuing a strip
    /// shares `[c, b]` or `[a, c]` with its predecessor (`c` = vertex `k -
    /// 1`).
    fn seq_block(
        seed: u64,
        n: usize,
        centre: [i32; 3],
        step: i32,
    ) -> (Vec<[i32; 3]>, Vec<[u16; 4]>) {
        let mut w = crate::test_walk::Walk::new(seed, centre, step);
        let mut pts: Vec<[i32; 3]> = (0..n).map(|_| w.next_point()).collect();
        let mut corners = Vec::new();
        let mut cur = [0u16; 3];
        for k in 0..n {
            let k16 = k as u16;
            cur = if k == 0 || w.rnd() % 16 == 0 {
                let b = pts.len() as u16;
                pts.push(w.next_point());
                pts.push(w.next_point());
                [b, b + 1, k16]
            } else if w.rnd() & 1 == 0 {
                [k16 - 1, cur[1], k16]
            } else {
                [cur[0], k16 - 1, k16]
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
            layout in 0u8..3,
        ) {
            let (eye, look) = if snap {
                ([0.0, 0.0, eye[2].abs().max(0.5).round()], [0.0; 3])
            } else {
                (eye, look)
            };
            let lat = Lattice::new(DVec3::ZERO, 1e-3);
            // Any layout, the decoder's, or the decoder's far from the eye
            // (offsets too large for hit_pass's `u64` keys: its slow path).
            // (Far: 2^23.2 lattice steps, a narrow field of view, so that
            // its triangles still cover samples.)
            let (pts, corners, eye, look, fov) = match layout {
                0 => { let (p, c) = block(seed, n, [0, 0, 0], step); (p, c, eye, look, 50.0) }
                1 => { let (p, c) = seq_block(seed, n, [0, 0, 0], step); (p, c, eye, look, 50.0) }
                _ => {
                    let (p, c) = seq_block(seed, n, [0, 0, -(9 << 20)], step.min(300));
                    (p, c, [eye[0] * 1e-3, eye[1] * 1e-3, 0.0], [0.0, 0.0, -1.0], 0.9)
                }
            };
            let s = IndexedStrips::from_parts(pts, corners).expect("valid indices");
            prop_assert_eq!(s.last_corner_is_triangle(), layout > 0);
            let tris = s.triangles();
            let cam = Camera::new(DVec3::from(eye), DVec3::from(look), DVec3::Y, fov, 64 - odd.0, 48 - odd.1);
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
