//! The reference ray caster: one primary ray per sample, Möller-Trumbore
//! ray-triangle intersection (Möller and Trumbore 1997) in `f32` over a BVH
//! (bvh.rs), on the decoded mesh (the lattice triangles as points). It is
//! the ground truth for compare.rs and the speed baseline; unlike the
//! streaming methods it keeps every triangle until the frame is traced.
//!
//! Triangles are stored in lattice units relative to the scene's centre, so
//! `f32` keeps `2^-24` of the scene size. A hit is accepted when its distance
//! from the eye plane exceeds the near distance; with back-face culling a
//! triangle is hit only from its counter-clockwise side.

use glam::{DVec3, Vec3};
use rayon::prelude::*;
use uts_format::LatticeTriangle;

use crate::bvh::Bvh;
use crate::camera::RayGrid;
use crate::framebuffer::{depth_key_f64, pack, EMPTY};
use crate::normal_code;
use crate::options::FaceCulling;

/// A triangle soup with its BVH, ready to trace.
pub struct Reference {
    tris: Vec<[[f32; 3]; 3]>,
    codes: Vec<u32>,
    bvh: Bvh,
    centre_lsb: DVec3,
}

/// A ray-triangle hit: ray parameter `t` and triangle index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHit {
    /// Distance along the unit ray direction, lattice units.
    pub t: f32,
    /// Triangle index in input order.
    pub tri: u32,
}

/// Möller-Trumbore: the ray parameter of the hit, if any, in `(t_min, t_max)`.
#[inline(always)]
pub fn moller_trumbore(
    o: Vec3,
    d: Vec3,
    tri: &[[f32; 3]; 3],
    cull_back: bool,
    t_min: f32,
    t_max: f32,
) -> Option<f32> {
    let v0 = Vec3::from(tri[0]);
    let e1 = Vec3::from(tri[1]) - v0;
    let e2 = Vec3::from(tri[2]) - v0;
    let p = d.cross(e2);
    let det = e1.dot(p);
    if cull_back {
        if det <= 0.0 {
            return None;
        }
    } else if det == 0.0 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - v0;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > t_min && t < t_max).then_some(t)
}

impl Reference {
    /// Decodes the lattice triangles (as points, in lattice units) and builds
    /// the BVH.
    pub fn build(tris: &[LatticeTriangle]) -> Reference {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for t in tris {
            for p in t {
                let p = DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        let centre_lsb = if tris.is_empty() {
            DVec3::ZERO
        } else {
            ((lo + hi) * 0.5).round()
        };
        let soup: Vec<[[f32; 3]; 3]> = tris
            .par_iter()
            .map(|t| t.map(|p| [0, 1, 2].map(|a| (p[a] as f64 - centre_lsb[a]) as f32)))
            .collect();
        let codes = tris
            .par_iter()
            .map(|t| normal_code::encode_i64(crate::triangle::plane_normal(t)))
            .collect();
        let bvh = Bvh::build(&soup);
        Reference {
            tris: soup,
            codes,
            bvh,
            centre_lsb,
        }
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.tris.len()
    }

    /// True when there are no triangles.
    pub fn is_empty(&self) -> bool {
        self.tris.is_empty()
    }

    /// Nearest hit of a ray (origin and unit direction in this soup's frame).
    pub fn intersect(&self, o: Vec3, d: Vec3, cull_back: bool, t_min: f32) -> Option<RayHit> {
        if self.bvh.nodes.is_empty() {
            return None;
        }
        // Keep zero direction components off the slab test's 0 * inf = NaN.
        let safe = |c: f32| {
            if c.abs() < 1e-30 {
                1e-30f32.copysign(c)
            } else {
                c
            }
        };
        let inv = Vec3::new(1.0 / safe(d.x), 1.0 / safe(d.y), 1.0 / safe(d.z));
        let mut best = RayHit {
            t: f32::INFINITY,
            tri: u32::MAX,
        };
        let mut stack = [0u32; 96];
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let node = &self.bvh.nodes[stack[sp] as usize];
            if node.count > 0 {
                let s = node.index as usize;
                for &ti in &self.bvh.order[s..s + node.count as usize] {
                    if let Some(t) =
                        moller_trumbore(o, d, &self.tris[ti as usize], cull_back, t_min, best.t)
                    {
                        best = RayHit { t, tri: ti };
                    }
                }
                continue;
            }
            let l = stack[sp] + 1;
            let r = node.index;
            let tl = self.slab(l, o, inv, best.t);
            let tr = self.slab(r, o, inv, best.t);
            match (tl, tr) {
                (Some(a), Some(b)) => {
                    let (near, far) = if a <= b { (l, r) } else { (r, l) };
                    if sp + 2 <= stack.len() {
                        stack[sp] = far;
                        stack[sp + 1] = near;
                        sp += 2;
                    }
                }
                (Some(_), None) => {
                    stack[sp] = l;
                    sp += 1;
                }
                (None, Some(_)) => {
                    stack[sp] = r;
                    sp += 1;
                }
                (None, None) => {}
            }
        }
        (best.tri != u32::MAX).then_some(best)
    }

    #[inline(always)]
    fn slab(&self, n: u32, o: Vec3, inv: Vec3, t_max: f32) -> Option<f32> {
        let node = &self.bvh.nodes[n as usize];
        let t0 = (Vec3::from(node.min) - o) * inv;
        let t1 = (Vec3::from(node.max) - o) * inv;
        let tn = t0.min(t1).max_element().max(0.0);
        let tf = t0.max(t1).min_element().min(t_max);
        (tn <= tf).then_some(tn)
    }

    /// Traces every ray of the grid (in parallel over rows); returns
    /// frame-buffer words like the streaming methods write. `eye_lsb` is the
    /// eye in lattice units.
    pub fn trace(
        &self,
        grid: &RayGrid,
        eye_lsb: DVec3,
        near_lsb: f64,
        culling: FaceCulling,
    ) -> Vec<u64> {
        let o = (eye_lsb - self.centre_lsb).as_vec3();
        let cull = culling == FaceCulling::Back;
        let w = grid.width as usize;
        let mut words = vec![EMPTY; grid.ray_count()];
        words
            .par_chunks_mut(w.max(1))
            .enumerate()
            .for_each(|(j, row)| {
                for (i, slot) in row.iter_mut().enumerate() {
                    let d = grid.ray_dir(i as u32, j as u32).normalize();
                    let cos = d.dot(grid.forward);
                    let t_min = (near_lsb / cos) as f32;
                    if let Some(h) = self.intersect(o, d.as_vec3(), cull, t_min) {
                        *slot = pack(depth_key_f64(h.t as f64), self.codes[h.tri as usize]);
                    }
                }
            });
        words
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moller_trumbore_hits_inside_and_misses_outside() {
        let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let d = Vec3::new(0.0, 0.0, -1.0);
        assert_eq!(
            moller_trumbore(Vec3::new(0.2, 0.2, 1.0), d, &tri, true, 0.0, 9.0),
            Some(1.0)
        );
        assert_eq!(
            moller_trumbore(Vec3::new(0.8, 0.8, 1.0), d, &tri, true, 0.0, 9.0),
            None
        );
        // Seen from behind: culled, or hit when both sides count.
        assert_eq!(
            moller_trumbore(Vec3::new(0.2, 0.2, -1.0), -d, &tri, true, 0.0, 9.0),
            None
        );
        assert_eq!(
            moller_trumbore(Vec3::new(0.2, 0.2, -1.0), -d, &tri, false, 0.0, 9.0),
            Some(1.0)
        );
    }

    #[test]
    fn bvh_and_brute_force_agree() {
        let mut tris = Vec::new();
        for i in 0..40i32 {
            for j in 0..40i32 {
                let z = (i * 7 + j * 13) % 11;
                tris.push([
                    [i * 10, j * 10, z],
                    [i * 10 + 10, j * 10, z],
                    [i * 10, j * 10 + 10, z + 3],
                ]);
            }
        }
        let r = Reference::build(&tris);
        for k in 0..200 {
            let o = Vec3::new(
                (k % 17) as f32 * 23.0 - r.centre_lsb.x as f32,
                (k % 13) as f32 * 29.0 - r.centre_lsb.y as f32,
                100.0,
            );
            let d = Vec3::new(0.01 * (k % 5) as f32, -0.02 * (k % 3) as f32, -1.0).normalize();
            let brute = (0..r.tris.len())
                .filter_map(|t| {
                    moller_trumbore(o, d, &r.tris[t], false, 0.0, f32::INFINITY).map(|x| (x, t))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let fast = r.intersect(o, d, false, 0.0);
            assert_eq!(
                brute.map(|b| b.0),
                fast.map(|f| f.t),
                "ray {k} o {o} d {d} brute {brute:?} root {:?}",
                r.bvh.nodes[0]
            );
        }
    }
}
