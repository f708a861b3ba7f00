//! Shading: Lambert with a headlight and one key light, averaged over the
//! samples of each pixel; a background colour that no shaded pixel takes.
//!
//! Surface colour: `c = 40 + 215 I` in red, `0.9 c` green, `0.75 c` blue, with
//! `I = 0.55 max(0, n.-d) + 0.45 max(0, n.k)` (`d` the unit ray direction,
//! `k` the key light from the upper left behind the viewer, in camera
//! coordinates). Normals facing away from the ray (seen from behind) are
//! flipped, so both sides shade alike. Every covered sample has red >= 40;
//! the background is `(0, 64, 128)`, red 0, and a pixel with at least one
//! covered sample out of 16 has red >= 40/16 rounded, i.e. >= 2: so
//! `red == 0` exactly marks background pixels, in every output image.

use glam::DVec3;

use crate::camera::RayGrid;
use crate::frame::Frame;

/// The background colour (sRGB bytes).
pub const BACKGROUND: [u8; 3] = [0, 64, 128];

/// An 8-bit RGB image.
#[derive(Clone, Debug, PartialEq)]
pub struct RgbImage {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Row-major RGB bytes.
    pub rgb: Vec<u8>,
}

/// Shades a frame into an image of `width / k x height / k` pixels.
pub fn shade(frame: &Frame, grid: &RayGrid) -> RgbImage {
    let k = frame.k.max(1);
    let (w, h) = (frame.width / k, frame.height / k);
    let key = key_light(grid);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    for py in 0..h {
        for px in 0..w {
            let mut acc = [0f64; 3];
            for sy in 0..k {
                for sx in 0..k {
                    let (i, j) = (px * k + sx, py * k + sy);
                    let c = match frame.hits[(j * frame.width + i) as usize] {
                        Some(hit) => {
                            let d = grid.ray_dir(i, j).normalize();
                            let mut n = hit.normal.as_dvec3();
                            if n.dot(d) > 0.0 {
                                n = -n;
                            }
                            let int = 0.55 * n.dot(-d).max(0.0) + 0.45 * n.dot(key).max(0.0);
                            let c = 40.0 + 215.0 * int.min(1.0);
                            [c, 0.9 * c, 0.75 * c]
                        }
                        None => BACKGROUND.map(|b| b as f64),
                    };
                    for a in 0..3 {
                        acc[a] += c[a];
                    }
                }
            }
            let o = ((py * w + px) * 3) as usize;
            let n = (k * k) as f64;
            for a in 0..3 {
                rgb[o + a] = (acc[a] / n).round().clamp(0.0, 255.0) as u8;
            }
        }
    }
    RgbImage {
        width: w,
        height: h,
        rgb,
    }
}

/// Normal image: `(n + 1) / 2` per channel of the first covered sample of
/// each pixel; background black.
pub fn normal_image(frame: &Frame) -> RgbImage {
    let k = frame.k.max(1);
    let (w, h) = (frame.width / k, frame.height / k);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    for py in 0..h {
        for px in 0..w {
            let hit = (0..k * k).find_map(|s| {
                frame.hits[((py * k + s / k) * frame.width + px * k + s % k) as usize]
            });
            if let Some(hit) = hit {
                let o = ((py * w + px) * 3) as usize;
                let n = hit.normal.as_dvec3();
                for (a, c) in [n.x, n.y, n.z].into_iter().enumerate() {
                    rgb[o + a] = ((c + 1.0) * 127.5).round().clamp(0.0, 255.0) as u8;
                }
            }
        }
    }
    RgbImage {
        width: w,
        height: h,
        rgb,
    }
}

/// A 16-bit depth image and the distance range it maps.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthImage {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Row-major values: 0 background; covered pixels map the nearest
    /// sample distance linearly from `near_m` (1) to `far_m` (65535).
    pub values: Vec<u16>,
    /// Distance of value 1, metres.
    pub near_m: f64,
    /// Distance of value 65535, metres.
    pub far_m: f64,
}

/// Depth image of the nearest sample distance per pixel.
pub fn depth_image(frame: &Frame) -> DepthImage {
    let k = frame.k.max(1);
    let (w, h) = (frame.width / k, frame.height / k);
    let px_t: Vec<Option<f64>> = (0..w * h)
        .map(|p| {
            let (px, py) = (p % w, p / w);
            (0..k * k)
                .filter_map(|s| {
                    frame.hits[((py * k + s / k) * frame.width + px * k + s % k) as usize]
                })
                .map(|h| h.t_m)
                .reduce(f64::min)
        })
        .collect();
    let near = px_t.iter().flatten().copied().fold(f64::INFINITY, f64::min);
    let far = px_t
        .iter()
        .flatten()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    let span = if far > near { far - near } else { 1.0 };
    let values = px_t
        .iter()
        .map(|t| match t {
            Some(t) => (1.0 + (t - near) / span * 65534.0)
                .round()
                .clamp(1.0, 65535.0) as u16,
            None => 0,
        })
        .collect();
    DepthImage {
        width: w,
        height: h,
        values,
        near_m: if near.is_finite() { near } else { 0.0 },
        far_m: if far.is_finite() { far } else { 0.0 },
    }
}

/// Unit direction towards the key light: upper left, behind the viewer.
pub fn key_light(grid: &RayGrid) -> DVec3 {
    (-grid.right * 0.5 - grid.down * 0.8 - grid.forward * 0.6).normalize()
}
