//! The pinhole camera: centre of projection `h`, screen basis, and the grid
//! of projection rays through pixel centres (method.md §6 set-up).
//!
//! Conventions (the same for every method):
//! - `eye_m`, `look_at_m` and `up` are in the object coordinate system (OCS),
//!   metres; `fov_y_deg` is the **vertical** field of view in degrees.
//! - The screen basis is `forward = normalize(look_at - eye)`,
//!   `right = normalize(forward x up)`, `down = forward x right` (image rows
//!   grow downwards, columns to the right).
//! - With supersampling factor `k` per axis (1, 2 or 4 for 1, 4, 16 samples)
//!   the ray grid has `W k x H k` rays. Ray `(i, j)` passes through the
//!   sample-grid point `x = i + 1/2 - W k / 2`, `y = j + 1/2 - H k / 2`
//!   (sample units) on the image plane at focal length
//!   `f = (H k / 2) / tan(fov_y / 2)` samples. So rays pass through the
//!   centres of the sample cells, and with even `W k`, `H k` no ray lies on
//!   the central column plane or central row plane: the two central rays of
//!   each row lie half a sample either side of it.
//! - The cell-border offset used by the `paper` method (formulas (5), (6)):
//!   with `u = x + W k / 2` (the position measured from the left screen edge in
//!   samples), the position pointer is `N = ceil(u - 1/2)`; cell `N` is the
//!   half-open interval `(N - 1/2, N + 1/2]`, whose borders are exactly the ray
//!   lines `N - 1` and `N`. See `paper.rs`.

use glam::DVec3;
use serde::Serialize;
use thiserror::Error;

/// Most rays (samples) a frame may have: `2^26`, i.e. 512 MiB of frame
/// buffer words plus the decoded frame.
pub const MAX_RAYS: u64 = 1 << 26;

/// A pinhole camera in the object coordinate system.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Camera {
    /// Centre of projection `h`, metres (OCS).
    pub eye_m: [f64; 3],
    /// The point the optical axis passes through, metres (OCS).
    pub look_at_m: [f64; 3],
    /// Approximate up direction (unitless, OCS); need not be unit length or
    /// orthogonal to the view direction, but must not be parallel to it.
    pub up: [f64; 3],
    /// Vertical field of view, degrees, in (0, 180).
    pub fov_y_deg: f64,
    /// Image width in pixels (at least 1).
    pub width_px: u32,
    /// Image height in pixels (at least 1).
    pub height_px: u32,
    /// Distance of the near plane from the eye along the optical axis,
    /// metres. Triangles with a vertex at or nearer than this plane are not
    /// projected (counted as near-culled); `None` means the default,
    /// `1e-3 x |look_at - eye|`.
    pub near_m: Option<f64>,
}

/// A camera that cannot produce an image.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CameraError {
    /// A coordinate or the field of view is NaN or infinite.
    #[error("camera {what} is not finite: {value:?}")]
    NonFinite {
        /// Which field.
        what: &'static str,
        /// Its value.
        value: [f64; 3],
    },
    /// Eye and look-at coincide, or up is parallel to the view direction.
    #[error("camera basis is degenerate: {0}; give a look-at point away from the eye and an up vector not parallel to the view direction")]
    Degenerate(&'static str),
    /// The field of view is outside (0, 180) degrees.
    #[error("vertical field of view {0} deg is outside (0, 180); use e.g. --fov 40")]
    Fov(f64),
    /// Width or height is zero or too large.
    #[error("image size {width} x {height} px is not usable (each side 1..=16384)")]
    Size {
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
    },
    /// Width x height x samples exceeds [`MAX_RAYS`].
    #[error("{width} x {height} px with {samples} samples per pixel is more than 2^26 rays (the frame buffers would not fit in memory); lower the size or the supersampling")]
    TooManyRays {
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
        /// Samples per pixel.
        samples: u32,
    },
    /// The near distance is not positive.
    #[error("near distance {0} m must be positive and finite")]
    Near(f64),
}

/// The orthonormal screen basis and focal length of a camera, for one
/// supersampling factor: everything a method needs, in `f64`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayGrid {
    /// Centre of projection, metres (OCS).
    pub eye_m: DVec3,
    /// Unit optical axis.
    pub forward: DVec3,
    /// Unit vector along image columns (to the right).
    pub right: DVec3,
    /// Unit vector along image rows (downwards).
    pub down: DVec3,
    /// Focal length in samples: `(H k / 2) / tan(fov_y / 2)`.
    pub focal_samples: f64,
    /// Ray columns: `W k`.
    pub width: u32,
    /// Ray rows: `H k`.
    pub height: u32,
    /// Samples per pixel axis `k`.
    pub k: u32,
    /// Near distance along the optical axis, metres.
    pub near_m: f64,
}

impl Camera {
    /// A camera with the default near plane.
    pub fn new(
        eye_m: DVec3,
        look_at_m: DVec3,
        up: DVec3,
        fov_y_deg: f64,
        width_px: u32,
        height_px: u32,
    ) -> Camera {
        Camera {
            eye_m: eye_m.to_array(),
            look_at_m: look_at_m.to_array(),
            up: up.to_array(),
            fov_y_deg,
            width_px,
            height_px,
            near_m: None,
        }
    }

    /// Checks the camera and builds the ray grid for `k` samples per pixel
    /// axis (`k` in 1..=8).
    pub fn ray_grid(&self, k: u32) -> Result<RayGrid, CameraError> {
        for (what, v) in [
            ("eye", self.eye_m),
            ("look-at", self.look_at_m),
            ("up", self.up),
        ] {
            if !v.iter().all(|c| c.is_finite()) {
                return Err(CameraError::NonFinite { what, value: v });
            }
        }
        if !(self.fov_y_deg > 0.0 && self.fov_y_deg < 180.0) {
            return Err(CameraError::Fov(self.fov_y_deg));
        }
        let k = k.clamp(1, 8);
        if self.width_px == 0
            || self.height_px == 0
            || self.width_px > 16384
            || self.height_px > 16384
        {
            return Err(CameraError::Size {
                width: self.width_px,
                height: self.height_px,
            });
        }
        let eye = DVec3::from(self.eye_m);
        let view = DVec3::from(self.look_at_m) - eye;
        let dist = view.length();
        if dist.is_nan() || dist <= 0.0 {
            return Err(CameraError::Degenerate("eye and look-at coincide"));
        }
        if !dist.is_finite() {
            return Err(CameraError::Degenerate(
                "the eye-to-look-at distance overflows a 64-bit float",
            ));
        }
        let forward = view / dist;
        let right = forward.cross(DVec3::from(self.up));
        let up_len = DVec3::from(self.up).length();
        if up_len == 0.0 {
            return Err(CameraError::Degenerate("up is the zero vector"));
        }
        if right.length() <= 1e-9 * up_len || right.length() == 0.0 || right.is_nan() {
            return Err(CameraError::Degenerate(
                "up is parallel to the view direction",
            ));
        }
        let right = right.normalize();
        let down = forward.cross(right);
        let near_m = self.near_m.unwrap_or(1e-3 * dist);
        if !(near_m > 0.0 && near_m.is_finite()) {
            return Err(CameraError::Near(near_m));
        }
        if (self.width_px as u64 * k as u64) * (self.height_px as u64 * k as u64) > MAX_RAYS {
            return Err(CameraError::TooManyRays {
                width: self.width_px,
                height: self.height_px,
                samples: k * k,
            });
        }
        let height = self.height_px * k;
        let focal_samples = 0.5 * height as f64 / (0.5 * self.fov_y_deg.to_radians()).tan();
        Ok(RayGrid {
            eye_m: eye,
            forward,
            right,
            down,
            focal_samples,
            width: self.width_px * k,
            height,
            k,
            near_m,
        })
    }
}

impl RayGrid {
    /// Image-plane offset `(x, y)` of ray `(i, j)` from the optical axis, in
    /// samples: `(i + 1/2 - W/2, j + 1/2 - H/2)`.
    pub fn ray_offset(&self, i: u32, j: u32) -> (f64, f64) {
        (
            i as f64 + 0.5 - 0.5 * self.width as f64,
            j as f64 + 0.5 - 0.5 * self.height as f64,
        )
    }

    /// Unnormalized direction of ray `(i, j)`: `f forward + x right + y down`
    /// (its length is in samples).
    pub fn ray_dir(&self, i: u32, j: u32) -> DVec3 {
        let (x, y) = self.ray_offset(i, j);
        self.forward * self.focal_samples + self.right * x + self.down * y
    }

    /// The pixel angle `alpha` at the image centre, radians: `1 / f`.
    pub fn alpha_rad(&self) -> f64 {
        1.0 / self.focal_samples
    }

    /// Number of rays.
    pub fn ray_count(&self) -> usize {
        self.width as usize * self.height as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cam(w: u32, h: u32) -> Camera {
        Camera::new(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, DVec3::Y, 90.0, w, h)
    }

    #[test]
    fn central_rays_straddle_the_axis_for_even_sizes() {
        let g = cam(4, 2).ray_grid(1).unwrap();
        assert_eq!(g.ray_offset(1, 0), (-0.5, -0.5));
        assert_eq!(g.ray_offset(2, 1), (0.5, 0.5));
        // 90 deg vertical fov: f = H/2.
        assert!((g.focal_samples - 1.0).abs() < 1e-12);
        // Camera looks down -z with y up: right is +x, down is -y.
        assert!((g.right - DVec3::X).length() < 1e-12);
        assert!((g.down + DVec3::Y).length() < 1e-12);
    }

    #[test]
    fn supersampling_refines_the_grid() {
        let g = cam(4, 2).ray_grid(2).unwrap();
        assert_eq!((g.width, g.height), (8, 4));
        assert!((g.focal_samples - 2.0).abs() < 1e-12);
    }

    #[test]
    fn bad_cameras_are_errors() {
        let mut c = cam(4, 2);
        c.fov_y_deg = 180.0;
        assert!(matches!(c.ray_grid(1), Err(CameraError::Fov(_))));
        let mut c = cam(4, 2);
        c.up = [0.0, 0.0, 1.0];
        assert!(matches!(c.ray_grid(1), Err(CameraError::Degenerate(_))));
        let mut c = cam(0, 2);
        assert!(matches!(c.ray_grid(1), Err(CameraError::Size { .. })));
        assert!(matches!(
            cam(16384, 16384).ray_grid(4),
            Err(CameraError::TooManyRays { .. })
        ));
        c = cam(4, 2);
        c.eye_m[0] = f64::NAN;
        assert!(matches!(c.ray_grid(1), Err(CameraError::NonFinite { .. })));
    }

    #[test]
    fn a_zero_up_and_an_overflowing_distance_are_named() {
        // Both were reported as "up is parallel to the view direction".
        let mut c = cam(4, 2);
        c.up = [0.0; 3];
        let e = c.ray_grid(1).unwrap_err().to_string();
        assert!(e.contains("up is the zero vector"), "{e}");
        let mut c = cam(4, 2);
        c.eye_m = [1e300, 0.0, 0.0];
        c.look_at_m = [-1e300, 0.0, 0.0];
        let e = c.ray_grid(1).unwrap_err().to_string();
        assert!(e.contains("overflows"), "{e}");
    }
}
