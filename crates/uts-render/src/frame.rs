//! A decoded frame: per sample, the hit distance in metres and the unit
//! plane normal, from the frame buffer's packed words (any method).

use glam::{DVec3, Vec3};

use crate::framebuffer::{depth_t2, unpack, DEPTH_FRAC_BITS, EMPTY};
use crate::normal_code;

/// One sample's hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance from the eye along the ray, metres (for `paper`, the
    /// distance of the nearest vertex, (9)).
    pub t_m: f64,
    /// Unit plane normal (counter-clockwise side), OCS.
    pub normal: Vec3,
}

/// The hits of every sample of a ray grid, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Sample columns.
    pub width: u32,
    /// Sample rows.
    pub height: u32,
    /// Samples per pixel axis (the image is `width / k x height / k`).
    pub k: u32,
    /// Per sample: the hit, or `None` for background.
    pub hits: Vec<Option<Hit>>,
}

impl Frame {
    /// Decodes packed words (see framebuffer.rs) with the lattice step `dl_m`.
    pub fn from_words(width: u32, height: u32, k: u32, words: &[u64], dl_m: f64) -> Frame {
        let scale = dl_m / (1u64 << DEPTH_FRAC_BITS) as f64;
        let hits = words
            .iter()
            .map(|&w| {
                (w != EMPTY).then(|| {
                    let (key, code) = unpack(w);
                    Hit {
                        t_m: depth_t2(key).sqrt() * scale,
                        normal: normal_code::decode(code).as_vec3(),
                    }
                })
            })
            .collect();
        Frame {
            width,
            height,
            k,
            hits,
        }
    }

    /// Samples with a hit.
    pub fn covered(&self) -> usize {
        self.hits.iter().filter(|h| h.is_some()).count()
    }

    /// The hit point of sample `(i, j)`: `eye + t * unit ray direction`.
    pub fn point(&self, grid: &crate::camera::RayGrid, i: u32, j: u32) -> Option<DVec3> {
        let h = self.hits[(j * self.width + i) as usize]?;
        Some(grid.eye_m + grid.ray_dir(i, j).normalize() * h.t_m)
    }
}
