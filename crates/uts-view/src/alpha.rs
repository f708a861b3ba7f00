//! The allowed angular error `alpha` derived from the screen (method.md §2,
//! §6): the angular spacing of the projection rays of a pinhole camera.
//!
//! Geometry: a flat screen of `W x H` pixels (both even), rays through pixel
//! centres, the centre of projection `h` on the screen's axis at the focal
//! distance `f = (min(W, H) / 2) / tan(beta / 2)` pixels, so that the
//! smallest view angle `beta` spans the short side edge to edge. Pixel
//! centres sit at half-integer offsets `x = +-0.5, +-1.5, ...` from the
//! axis because the counts are even.
//!
//! Three derivations are offered ([`AlphaFrom`]):
//! - [`AlphaFrom::Uniform`]: `beta / min(W, H)`, the view angle shared
//!   evenly among the pixels. This is the article's: `0.75 / 768 = 1/1024`.
//! - [`AlphaFrom::Centre`]: the exact spacing of the two central rays,
//!   `2 atan(0.5 / f) = 2 atan(tan(beta/2) / min(W, H))`, larger than the
//!   uniform value by about `tan(beta/2) / (beta/2)` (5 % at 0.75 rad).
//! - [`AlphaFrom::Corner`]: the smallest spacing between neighbouring rays
//!   anywhere on the screen, which is at the corners. Off-axis by angle
//!   `theta`, a pixel step along the radial direction subtends about
//!   `cos^2(theta) / f`, so corner pixels are the smallest. Only this value
//!   guarantees condition (1) ("at most one ray per triangle") over the
//!   whole screen; it is the default derivation, see
//!   [`ViewSpec`](crate::ViewSpec).

use serde::{Deserialize, Serialize};

/// How `alpha` is derived from the screen when it is not given in radians.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AlphaFrom {
    /// `beta / min(W, H)`: the article's derivation (1/1024 rad for its
    /// example), equal to the centre spacing to first order in `1/f`.
    Uniform,
    /// The exact angle between the two central rays, `2 atan(0.5 / f)`.
    Centre,
    /// The smallest angle between neighbouring rays, at the screen corners
    /// (the safe choice: condition (1) then holds everywhere on the screen).
    Corner,
}

impl AlphaFrom {
    /// Every variant, in documentation order.
    pub const ALL: [AlphaFrom; 3] = [AlphaFrom::Uniform, AlphaFrom::Centre, AlphaFrom::Corner];

    /// The lowercase name used in TOML files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            AlphaFrom::Uniform => "uniform",
            AlphaFrom::Centre => "centre",
            AlphaFrom::Corner => "corner",
        }
    }

    /// `alpha` in radians for a `width_px x height_px` screen whose smallest
    /// view angle is `beta_rad`.
    pub fn alpha_rad(self, width_px: u32, height_px: u32, beta_rad: f64) -> f64 {
        match self {
            AlphaFrom::Uniform => beta_rad / width_px.min(height_px) as f64,
            AlphaFrom::Centre => 2.0 * (0.5 / focal_px(width_px, height_px, beta_rad)).atan(),
            AlphaFrom::Corner => min_ray_spacing_rad(width_px, height_px, beta_rad),
        }
    }
}

/// Focal distance of the pinhole in pixels: `(min(W, H) / 2) / tan(beta / 2)`.
pub fn focal_px(width_px: u32, height_px: u32, beta_rad: f64) -> f64 {
    0.5 * width_px.min(height_px) as f64 / (0.5 * beta_rad).tan()
}

/// Angle in radians between the rays through two pixel centres given in
/// pixels from the screen's axis, for focal distance `f_px`.
pub fn ray_angle_rad(a_px: [f64; 2], b_px: [f64; 2], f_px: f64) -> f64 {
    let a = [a_px[0], a_px[1], f_px];
    let b = [b_px[0], b_px[1], f_px];
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let c = (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt();
    c.atan2(dot)
}

/// The smallest angle between neighbouring rays (same row or same column)
/// on the screen, radians.
///
/// The spacing between columns at `(x, y)` shrinks as `|x|` grows, so its
/// minimum over `x` is on the outermost column; over `y` it is first rising
/// then falling, so its minimum is on the central or the outermost row.
/// Rows likewise. The function takes the minimum over those candidates,
/// which is the corner for every field of view below about 100 degrees.
pub fn min_ray_spacing_rad(width_px: u32, height_px: u32, beta_rad: f64) -> f64 {
    let f = focal_px(width_px, height_px, beta_rad);
    let xo = 0.5 * width_px as f64 - 0.5; // outermost column centre
    let yo = 0.5 * height_px as f64 - 0.5; // outermost row centre
    let mut best = f64::INFINITY;
    for y in [0.5, yo] {
        best = best.min(ray_angle_rad([xo - 1.0, y], [xo, y], f));
    }
    for x in [0.5, xo] {
        best = best.min(ray_angle_rad([x, yo - 1.0], [x, yo], f));
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn uniform_reproduces_the_article() {
        assert_eq!(AlphaFrom::Uniform.alpha_rad(1024, 768, 0.75), 1.0 / 1024.0);
    }

    #[test]
    fn centre_is_the_exact_pinhole_spacing() {
        // f = 384 / tan(0.375) = 975.544 px; 2 atan(0.5 / f) = 1.025069e-3 rad.
        let f = focal_px(1024, 768, 0.75);
        assert!((f - 975.544).abs() < 1e-3, "{f}");
        let a = AlphaFrom::Centre.alpha_rad(1024, 768, 0.75);
        assert!((a - 1.025_069e-3).abs() < 1e-9, "{a}");
    }

    #[test]
    fn corner_is_about_cos_squared_of_the_centre() {
        // Corner pixel centre (511.5, 383.5): tan(theta) = 639.3 / 975.54,
        // cos^2(theta) = 0.6996; the spacing is between cos^2 and cos of
        // theta times 1/f, nearer cos^2 along the longer (x) axis.
        let a = AlphaFrom::Corner.alpha_rad(1024, 768, 0.75);
        let f = focal_px(1024, 768, 0.75);
        let r = (511.5f64.powi(2) + 383.5f64.powi(2)).sqrt();
        let cos2 = 1.0 / (1.0 + (r / f).powi(2));
        assert!(a > cos2 / f && a < cos2.sqrt() / f, "{a} vs {}", cos2 / f);
        // Smaller than any spacing on the central row or column.
        assert!(a < AlphaFrom::Centre.alpha_rad(1024, 768, 0.75));
        let edge = ray_angle_rad([510.5, 0.5], [511.5, 0.5], f);
        assert!(a < edge);
        // Hand value (acos of the normalized dot product of the two corner rays).
        assert!((a - 7.708_160e-4).abs() < 1e-9, "{a}");
    }

    #[test]
    fn ray_angle_on_axis_is_atan_sum() {
        let f = 100.0;
        let a = ray_angle_rad([-0.5, 0.0], [0.5, 0.0], f);
        assert!((a - 2.0 * (0.005f64).atan()).abs() < 1e-15);
    }

    proptest! {
        #[test]
        fn corner_is_the_smallest_spacing_on_the_screen(
            hw in 1u32..40, hh in 1u32..40, beta in 0.05f64..1.8
        ) {
            let (w, h) = (2 * hw, 2 * hh);
            let f = focal_px(w, h, beta);
            let corner = min_ray_spacing_rad(w, h, beta);
            // Brute force over every neighbouring pair of the screen.
            let mut brute = f64::INFINITY;
            for j in 0..h {
                for i in 0..w {
                    let x = i as f64 - 0.5 * w as f64 + 0.5;
                    let y = j as f64 - 0.5 * h as f64 + 0.5;
                    if i + 1 < w {
                        brute = brute.min(ray_angle_rad([x, y], [x + 1.0, y], f));
                    }
                    if j + 1 < h {
                        brute = brute.min(ray_angle_rad([x, y], [x, y + 1.0], f));
                    }
                }
            }
            prop_assert!((corner - brute).abs() <= 1e-12 * brute, "{corner} {brute}");
            prop_assert!(corner <= AlphaFrom::Centre.alpha_rad(w, h, beta) * (1.0 + 1e-12));
        }
    }
}
