//! The frame-buffer words of a pass's hits at once: for the `paper` fast
//! path's hits (paper_strips.rs), gathered one by one into columns of
//! their three corners, one branch-free loop (SIMD, AVX-512 with CD where
//! the CPU has it, chosen at run time) makes each hit's word `depth_key
//! << 24 | normal_code`, exactly as the per-hit code makes it: the nearest
//! corner by `e'` with stage 3's tie rule ([`crate::paper`]), the depth
//! key of `|(q - h) 2^8 - h_frac|^2` ([`crate::framebuffer::depth_key_of`])
//! and the octahedral code of the plane normal
//! ([`crate::normal_code::encode_i64`] of
//! [`crate::triangle::plane_normal`]), instead of a data-dependent branch
//! per hit for the nearest corner and a division and branches per winning
//! write for the code.
//!
//! Valid for corners of a block whose extent keeps the plane normal below
//! `2^31` per component (paper.rs's `i32`-normal bound, checked per
//! block): the normal is then `plane_normal_small`'s, computed in `i32`.
//! A hit whose nearest corner is too far for the `u64` key gets the word 0
//! (no hit has the word 0: its corners lie beyond the near plane, so its
//! squared distance is not 0), and the caller makes that one the slow way.

use crate::framebuffer::{depth_key_u64_flat, pack, DEPTH_FRAC_BITS};
use crate::normal_code;
use crate::transform::LatticeView;

/// The corners of a pass's hits, three columns each (corner `c` of hit
/// `j` at `[c][j]`): `x | y << 32` (as `u32`s), `z` and `e'`.
pub struct HitCorners<'a> {
    /// `x | y << 32`.
    pub xy: [&'a [u64]; 3],
    /// `z`.
    pub z: [&'a [i32]; 3],
    /// `e'`.
    pub e: [&'a [i64]; 3],
}

/// Writes the word of every hit `j < word.len()` (see the module doc).
pub fn run(view: &LatticeView, c: &HitCorners<'_>, word: &mut [u64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu_features::has_avx512_cd() {
            // SAFETY: the CPU has every feature `run_avx512` is compiled
            // for (F, DQ, VL, BW, CD), checked just above.
            unsafe { run_avx512(view, c, word) };
            return;
        }
    }
    run_any(view, c, word);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx512bw,avx512cd")]
unsafe fn run_avx512(view: &LatticeView, c: &HitCorners<'_>, word: &mut [u64]) {
    run_any(view, c, word);
}

#[inline(always)]
fn run_any(view: &LatticeView, c: &HitCorners<'_>, word: &mut [u64]) {
    let n = word.len();
    let n = [0, 1, 2].iter().fold(n, |n, &i| {
        n.min(c.xy[i].len()).min(c.z[i].len()).min(c.e[i].len())
    });
    let word = &mut word[..n];
    let (xy0, xy1, xy2) = (&c.xy[0][..n], &c.xy[1][..n], &c.xy[2][..n]);
    let (z0, z1, z2) = (&c.z[0][..n], &c.z[1][..n], &c.z[2][..n]);
    let (e0, e1, e2) = (&c.e[0][..n], &c.e[1][..n], &c.e[2][..n]);
    let (hi, hf) = (view.h_i, view.h_frac_fx);
    for j in 0..n {
        let p = |xy: u64, z: i32| [xy as u32 as i32, (xy >> 32) as u32 as i32, z];
        let t = [p(xy0[j], z0[j]), p(xy1[j], z1[j]), p(xy2[j], z2[j])];
        // Stage 3's nearest corner: the first of equal `e'`, corner 2
        // before corner 1 (paper.rs's `nearest_corner`).
        let (ea, eb, ec) = (e0[j], e1[j], e2[j]);
        let (m01, e01) = if ea <= eb { (t[0], ea) } else { (t[1], eb) };
        let tm = if e01 <= ec { m01 } else { t[2] };
        let r = [0, 1, 2]
            .map(|a| ((tm[a] as i64).wrapping_sub(hi[a]) << DEPTH_FRAC_BITS).wrapping_sub(hf[a]));
        let big = r[0].unsigned_abs() | r[1].unsigned_abs() | r[2].unsigned_abs();
        let sq = |x: i64| x.wrapping_mul(x) as u64;
        let t2 = sq(r[0]).wrapping_add(sq(r[1])).wrapping_add(sq(r[2]));
        // `plane_normal_small`, in `i32` (the block bound keeps it there).
        let u = [0, 1, 2].map(|a| t[1][a].wrapping_sub(t[0][a]));
        let w = [0, 1, 2].map(|a| t[2][a].wrapping_sub(t[0][a]));
        let m = |a: i32, b: i32| a.wrapping_mul(b);
        let nrm = [
            m(u[1], w[2]).wrapping_sub(m(u[2], w[1])) as i64,
            m(u[2], w[0]).wrapping_sub(m(u[0], w[2])) as i64,
            m(u[0], w[1]).wrapping_sub(m(u[1], w[0])) as i64,
        ];
        let wd = pack(depth_key_u64_flat(t2), normal_code::encode_small(nrm));
        word[j] = if big < 1 << 31 { wd } else { 0 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Camera;
    use crate::framebuffer::depth_key_of;
    use crate::paper::nearest_corner;
    use crate::transform::LatticeBox;
    use crate::triangle::plane_normal;
    use glam::DVec3;
    use proptest::prelude::*;
    use uts_format::Lattice;

    proptest! {
        /// Every hit's word is the per-hit code's (`pack(depth_key_of(r_m),
        /// encode_i64(plane_normal))`, or 0 only where the offsets are too
        /// large for the `u64` key), for corners near and far from the eye,
        /// with ties in `e'`, in the AVX-512 and the portable builds
        /// (degenerate triangles, which never hit, aside).
        #[test]
        fn words_equal_the_per_hit_words(
            seed in any::<u64>(),
            eye in proptest::array::uniform3(-3.0f64..3.0),
            centre in proptest::array::uniform3(-(1i32 << 24)..1 << 24),
            step in prop_oneof![Just(2), Just(300), Just(8000)],
            n in 1usize..300,
        ) {
            let mut w = crate::test_walk::Walk::new(seed, centre, step);
            let lat = Lattice::new(DVec3::ZERO, 1e-3);
            let cam = Camera::new(DVec3::from(eye), DVec3::ZERO, DVec3::Y, 50.0, 64, 48);
            let Ok(grid) = cam.ray_grid(1) else { return Ok(()) };
            let scene = LatticeBox { min: [-(1 << 25); 3], max: [1 << 25; 3] };
            let Ok(view) = LatticeView::new(&grid, &lat, scene) else { return Ok(()) };
            let mut cols: [[Vec<u64>; 3]; 1] = Default::default();
            let (mut zc, mut ec): ([Vec<i32>; 3], [Vec<i64>; 3]) = Default::default();
            let mut want = Vec::new();
            for _ in 0..n {
                let mut t = [[0i32; 3]; 3];
                for (c, q) in t.iter_mut().enumerate() {
                    for a in 0..3 {
                        q[a] = centre[a] + w.offset();
                    }
                    let e = if w.rnd() % 4 == 0 { 7 } else { view.project(q)[2] };
                    cols[0][c].push((q[0] as u32 as u64) | ((q[1] as u32 as u64) << 32));
                    zc[c].push(q[2]);
                    ec[c].push(e);
                }
                let e = [ec[0][want.len()], ec[1][want.len()], ec[2][want.len()]];
                let r = view.relative(&t[nearest_corner(e[0], e[1], e[2])]);
                let nrm = plane_normal(&t);
                let code = normal_code::encode_i64(nrm);
                let small = r.iter().all(|x| x.unsigned_abs() < 1 << 31);
                // (A degenerate triangle never hits: its word is not used.)
                want.push((pack(depth_key_of(&r), code), small, nrm != [0; 3]));
            }
            let c = HitCorners {
                xy: [&cols[0][0], &cols[0][1], &cols[0][2]],
                z: [&zc[0], &zc[1], &zc[2]],
                e: [&ec[0], &ec[1], &ec[2]],
            };
            for portable in [false, true] {
                crate::cpu_features::force_portable(portable);
                let mut got = vec![1u64; n];
                run(&view, &c, &mut got);
                crate::cpu_features::force_portable(false);
                for (g, &(w, small, used)) in got.iter().zip(&want) {
                    if !used {
                        continue;
                    }
                    if small {
                        prop_assert_eq!(*g, w);
                    } else {
                        prop_assert_eq!(*g, 0);
                    }
                }
            }
        }
    }
}
