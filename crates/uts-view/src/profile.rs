//! The view profile: the visualization system (VS) that a UTS is made for
//! (screen, smallest view angle, allowed angular error `alpha`, `Dmin`, the
//! positioning coefficient `M`, frame period), method.md §2, §4, §5.
//!
//! A profile is assembled from layers: the built-in article example, then a
//! TOML file, then command-line flags (each a [`ViewSpec`] of optional
//! fields; a later layer overrides an earlier one), and is then resolved and
//! validated into a [`ViewProfile`].
//!
//! # TOML fields (all optional)
//! | field | unit | default | range |
//! |---|---|---|---|
//! | `width_px` | pixels | 1024 | even, 2..=65536 |
//! | `height_px` | pixels | 768 | even, 2..=65536 |
//! | `beta_rad` or `fov_deg` | rad / degrees | 0.75 rad | (0, pi) |
//! | `alpha_rad` or `alpha_from` | rad / `"uniform"`, `"centre"`, `"corner"` | see below | (0, beta] |
//! | `dmin_m` | metres | from (15) and the object's size | (0, 1e9] |
//! | `m` | LSB steps per `Lmax` | 25 | [2, 65536] |
//! | `frame_ms` | milliseconds | 33 | (0, 1e6] |
//!
//! `beta` is the *smallest* view angle of the screen: it spans the shorter
//! side (the height of a landscape screen).
//!
//! # Which `alpha`
//! The built-in profile is the article's example and states its
//! `alpha = 1/1024 rad` explicitly (it equals [`AlphaFrom::Uniform`],
//! `0.75 / 768`), so `uts budget` with no view options reproduces the
//! article's numbers. As soon as a file or a flag changes the screen
//! (`width_px`, `height_px`, `beta_rad`/`fov_deg`) without giving `alpha`,
//! that built-in value no longer describes the screen and `alpha` is derived
//! with [`AlphaFrom::Corner`], the default derivation. Why corner: the ray
//! spacing is smallest at the screen corners (between `cos^2` and `cos` of
//! the off-axis angle times the centre value: 7.708e-4 rad, 0.79 x 1/1024,
//! for the article's screen), so an
//! `alpha` taken at the centre lets triangles near the corners span two rays
//! and breaks the "at most one ray per triangle" property the renderer
//! relies on. Use `alpha_from = "uniform"` to reproduce the article's
//! derivation on another screen.
//!
//! # Example file
//! ```toml
//! width_px = 1920
//! height_px = 1080
//! fov_deg = 40
//! alpha_from = "corner"
//! m = 25
//! frame_ms = 16.7
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::alpha::AlphaFrom;
use crate::formulas;

/// Screen width of the article's example, pixels.
pub const ARTICLE_WIDTH_PX: u32 = 1024;
/// Screen height of the article's example, pixels.
pub const ARTICLE_HEIGHT_PX: u32 = 768;
/// Smallest view angle of the article's example, radians.
pub const ARTICLE_BETA_RAD: f64 = 0.75;
/// Allowed angular error of the article's example, radians (1/1024).
pub const ARTICLE_ALPHA_RAD: f64 = 1.0 / 1024.0;
/// The article's positioning coefficient `M`.
pub const ARTICLE_M: f64 = 25.0;
/// The article's frame period, seconds (33 ms).
pub const ARTICLE_FRAME_S: f64 = 0.033;

/// Largest screen side accepted, pixels.
pub const MAX_SCREEN_PX: u32 = 65_536;

/// A problem with a view profile: a file that cannot be read or parsed,
/// conflicting fields, or a value out of range.
#[derive(Debug, Error)]
pub enum ViewError {
    /// The profile file could not be read.
    #[error("cannot read view profile {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The profile file is not valid TOML or has an unknown or mistyped field.
    #[error("{origin}: not a valid view profile: {message}")]
    Toml {
        /// The file (or "flags").
        origin: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// Two fields that say the same thing were both given in one layer.
    #[error("{origin}: `{first}` and `{second}` both given; give only one of them")]
    Conflict {
        /// The file, or "flags".
        origin: String,
        /// One field.
        first: &'static str,
        /// The other.
        second: &'static str,
    },
    /// A screen side is odd, zero or too large.
    #[error(
        "screen {axis} is {value} px: it must be even and in 2..={MAX_SCREEN_PX} \
         (the method puts the centre of projection between the two central rays)"
    )]
    ScreenSize {
        /// "width" or "height".
        axis: &'static str,
        /// The rejected value.
        value: u32,
    },
    /// A number is NaN, infinite or outside its range.
    #[error("{name} = {} is outside {expected}", readable(*value))]
    OutOfRange {
        /// Field name with unit, e.g. `dmin_m`.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// The accepted range, e.g. "(0, 1e9] m".
        expected: String,
    },
}

/// A number as an error message shows it: plain where that is short,
/// scientific where plain would run to dozens of digits (`1e300`, `1e-30`).
pub fn readable(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// One layer of a view profile: every field optional; see the module docs
/// for units, defaults and ranges.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViewSpec {
    /// Screen width, pixels.
    pub width_px: Option<u32>,
    /// Screen height, pixels.
    pub height_px: Option<u32>,
    /// Smallest view angle, radians (excludes `fov_deg`).
    pub beta_rad: Option<f64>,
    /// Smallest view angle, degrees (excludes `beta_rad`).
    pub fov_deg: Option<f64>,
    /// Allowed angular error, radians (excludes `alpha_from`).
    pub alpha_rad: Option<f64>,
    /// Derive `alpha` from the screen (excludes `alpha_rad`).
    pub alpha_from: Option<AlphaFrom>,
    /// Minimal viewing distance, metres.
    pub dmin_m: Option<f64>,
    /// Positioning coefficient `M` of (17).
    pub m: Option<f64>,
    /// Frame period, milliseconds.
    pub frame_ms: Option<f64>,
}

/// Where the profile's `alpha` came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AlphaSource {
    /// Given in radians by a file or a flag.
    Explicit,
    /// The built-in article example's 1/1024 rad.
    Article,
    /// Derived from the screen.
    Derived(AlphaFrom),
}

/// Where the profile's `Dmin` came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DminSource {
    /// Given in metres by a file or a flag.
    Explicit,
    /// Formula (15): the distance at which the object fits the screen.
    FitToScreen,
}

/// A resolved, validated view profile.
///
/// Build it with [`ViewProfile::article`] or [`ViewSpec::resolve`]; the
/// fields are public for reading, and [`ViewProfile::validate`] re-checks a
/// profile built by hand.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ViewProfile {
    /// Screen `[width, height]`, pixels, both even.
    pub screen_px: [u32; 2],
    /// Smallest view angle `beta`, radians (spans the shorter screen side).
    pub beta_rad: f64,
    /// Allowed angular error `alpha`, radians.
    pub alpha_rad: f64,
    /// Where `alpha_rad` came from.
    pub alpha_source: AlphaSource,
    /// Minimal viewing distance `Dmin`, metres, when known.
    pub dmin_m: Option<f64>,
    /// Where `dmin_m` came from, when known.
    pub dmin_source: Option<DminSource>,
    /// Positioning coefficient `M` of (17): LSB steps per `Lmax`.
    pub m: f64,
    /// Frame period `T_frame` of (20), seconds.
    pub frame_s: f64,
}

impl ViewProfile {
    /// The article's example: 1024 x 768, `beta = 0.75 rad`,
    /// `alpha = 1/1024 rad`, `M = 25`, 33 ms, `Dmin` unknown.
    pub fn article() -> ViewProfile {
        ViewProfile {
            screen_px: [ARTICLE_WIDTH_PX, ARTICLE_HEIGHT_PX],
            beta_rad: ARTICLE_BETA_RAD,
            alpha_rad: ARTICLE_ALPHA_RAD,
            alpha_source: AlphaSource::Article,
            dmin_m: None,
            dmin_source: None,
            m: ARTICLE_M,
            frame_s: ARTICLE_FRAME_S,
        }
    }

    /// Number of projection rays `R = W * H`.
    pub fn rays(&self) -> u64 {
        self.screen_px[0] as u64 * self.screen_px[1] as u64
    }

    /// `alpha` by one of the derivations for this profile's screen, radians.
    pub fn derived_alpha_rad(&self, from: AlphaFrom) -> f64 {
        from.alpha_rad(self.screen_px[0], self.screen_px[1], self.beta_rad)
    }

    /// Sets `Dmin` explicitly (metres), checked like a flag.
    pub fn with_dmin_m(mut self, dmin_m: f64) -> Result<ViewProfile, ViewError> {
        check_dmin(dmin_m)?;
        self.dmin_m = Some(dmin_m);
        self.dmin_source = Some(DminSource::Explicit);
        Ok(self)
    }

    /// `Dmin` in metres: the profile's own, or else formula (15) for an
    /// object of largest size `l_ts_m`.
    pub fn dmin_or_fit_m(&self, l_ts_m: f64) -> f64 {
        self.dmin_m
            .unwrap_or_else(|| formulas::dmin_fit_m(l_ts_m, self.beta_rad))
    }

    /// `Lmax` of condition (1) in metres, when `Dmin` is known.
    pub fn lmax_m(&self) -> Option<f64> {
        self.dmin_m.map(|d| formulas::lmax_m(d, self.alpha_rad))
    }

    /// Checks every field's range (see the module docs).
    pub fn validate(&self) -> Result<(), ViewError> {
        check_screen("width", self.screen_px[0])?;
        check_screen("height", self.screen_px[1])?;
        check_beta(self.beta_rad)?;
        check_alpha(self.alpha_rad, self.beta_rad)?;
        if let Some(d) = self.dmin_m {
            check_dmin(d)?;
        }
        check_range(
            "m",
            self.m,
            2.0,
            65_536.0,
            "[2, 65536] LSB steps per Lmax",
            false,
        )?;
        check_range(
            "frame_ms",
            self.frame_s * 1e3,
            0.0,
            1e6,
            "(0, 1e6] ms",
            true,
        )?;
        Ok(())
    }
}

impl Default for ViewProfile {
    fn default() -> Self {
        ViewProfile::article()
    }
}

impl ViewSpec {
    /// Parses a TOML profile; `origin` names it in errors (a file name).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<ViewSpec, ViewError> {
        let spec: ViewSpec = toml::from_str(text).map_err(|e| ViewError::Toml {
            origin: origin.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        spec.check_conflicts(origin)?;
        Ok(spec)
    }

    /// Reads and parses a TOML profile file.
    pub fn load(path: &Path) -> Result<ViewSpec, ViewError> {
        let text = std::fs::read_to_string(path).map_err(|source| ViewError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        ViewSpec::from_toml_str(&text, &path.display().to_string())
    }

    /// Rejects a layer that gives both forms of the view angle or of alpha.
    pub fn check_conflicts(&self, origin: &str) -> Result<(), ViewError> {
        let conflict = |first, second| ViewError::Conflict {
            origin: origin.to_string(),
            first,
            second,
        };
        if self.beta_rad.is_some() && self.fov_deg.is_some() {
            return Err(conflict("beta_rad", "fov_deg"));
        }
        if self.alpha_rad.is_some() && self.alpha_from.is_some() {
            return Err(conflict("alpha_rad", "alpha_from"));
        }
        Ok(())
    }

    /// This layer with `top` laid over it: each field `top` gives wins. The
    /// view angle (`beta_rad`/`fov_deg`) and alpha (`alpha_rad`/
    /// `alpha_from`) are replaced as pairs, so a flag `--fov-deg` overrides a
    /// file's `beta_rad`.
    pub fn overlay(&self, top: &ViewSpec) -> ViewSpec {
        let angle_top = top.beta_rad.is_some() || top.fov_deg.is_some();
        let alpha_top = top.alpha_rad.is_some() || top.alpha_from.is_some();
        ViewSpec {
            width_px: top.width_px.or(self.width_px),
            height_px: top.height_px.or(self.height_px),
            beta_rad: if angle_top {
                top.beta_rad
            } else {
                self.beta_rad
            },
            fov_deg: if angle_top { top.fov_deg } else { self.fov_deg },
            alpha_rad: if alpha_top {
                top.alpha_rad
            } else {
                self.alpha_rad
            },
            alpha_from: if alpha_top {
                top.alpha_from
            } else {
                self.alpha_from
            },
            dmin_m: top.dmin_m.or(self.dmin_m),
            m: top.m.or(self.m),
            frame_ms: top.frame_ms.or(self.frame_ms),
        }
    }

    /// True when this layer changes the screen or the view angle.
    pub fn changes_screen(&self) -> bool {
        self.width_px.is_some()
            || self.height_px.is_some()
            || self.beta_rad.is_some()
            || self.fov_deg.is_some()
    }

    /// The validated profile: this spec laid over the built-in article
    /// example. `Dmin` is this spec's, or else, when `object_size_m` (the
    /// object's largest linear size `l_TS`, metres) is given, formula (15);
    /// otherwise unknown. `alpha` follows the rule in the module docs.
    pub fn resolve(&self, object_size_m: Option<f64>) -> Result<ViewProfile, ViewError> {
        self.check_conflicts("view options")?;
        let base = ViewProfile::article();
        let width = self.width_px.unwrap_or(base.screen_px[0]);
        let height = self.height_px.unwrap_or(base.screen_px[1]);
        check_screen("width", width)?;
        check_screen("height", height)?;
        let beta_rad = match (self.beta_rad, self.fov_deg) {
            (Some(b), _) => b,
            (None, Some(deg)) => {
                check_range("fov_deg", deg, 0.0, 180.0, "(0, 180) degrees", true)?;
                deg.to_radians()
            }
            (None, None) => base.beta_rad,
        };
        check_beta(beta_rad)?;
        let (alpha_rad, alpha_source) = match (self.alpha_rad, self.alpha_from) {
            (Some(a), _) => (a, AlphaSource::Explicit),
            (None, Some(from)) => (
                from.alpha_rad(width, height, beta_rad),
                AlphaSource::Derived(from),
            ),
            (None, None) if !self.changes_screen() => (base.alpha_rad, AlphaSource::Article),
            (None, None) => (
                AlphaFrom::Corner.alpha_rad(width, height, beta_rad),
                AlphaSource::Derived(AlphaFrom::Corner),
            ),
        };
        let frame_s = self.frame_ms.map_or(base.frame_s, |ms| ms * 1e-3);
        let mut p = ViewProfile {
            screen_px: [width, height],
            beta_rad,
            alpha_rad,
            alpha_source,
            dmin_m: None,
            dmin_source: None,
            m: self.m.unwrap_or(base.m),
            frame_s,
        };
        if let Some(d) = self.dmin_m {
            p.dmin_m = Some(d);
            p.dmin_source = Some(DminSource::Explicit);
        } else if let Some(l) = object_size_m {
            check_range("object size l_TS", l, 0.0, 1e9, "(0, 1e9] m", true)?;
            p.dmin_m = Some(formulas::dmin_fit_m(l, beta_rad));
            p.dmin_source = Some(DminSource::FitToScreen);
        }
        p.validate()?;
        Ok(p)
    }
}

fn check_screen(axis: &'static str, value: u32) -> Result<(), ViewError> {
    if !(2..=MAX_SCREEN_PX).contains(&value) || value % 2 != 0 {
        return Err(ViewError::ScreenSize { axis, value });
    }
    Ok(())
}

fn check_beta(beta_rad: f64) -> Result<(), ViewError> {
    check_range(
        "beta_rad",
        beta_rad,
        0.0,
        std::f64::consts::PI,
        "(0, pi) rad",
        true,
    )
}

fn check_alpha(alpha_rad: f64, beta_rad: f64) -> Result<(), ViewError> {
    if !(alpha_rad > 0.0 && alpha_rad <= beta_rad) {
        return Err(ViewError::OutOfRange {
            name: "alpha_rad",
            value: alpha_rad,
            expected: format!("(0, beta = {beta_rad}] rad"),
        });
    }
    Ok(())
}

fn check_dmin(dmin_m: f64) -> Result<(), ViewError> {
    check_range("dmin_m", dmin_m, 0.0, 1e9, "(0, 1e9] m", true)
}

/// Checks `min < v <= max` (`open_min`) or `min <= v <= max`; for
/// `beta_rad` and `fov_deg` the upper end is open too.
fn check_range(
    name: &'static str,
    v: f64,
    min: f64,
    max: f64,
    expected: &str,
    open_min: bool,
) -> Result<(), ViewError> {
    let open_max = name == "beta_rad" || name == "fov_deg";
    let lo = if open_min { v > min } else { v >= min };
    let hi = if open_max { v < max } else { v <= max };
    if !(lo && hi) {
        return Err(ViewError::OutOfRange {
            name,
            value: v,
            expected: expected.to_string(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_is_the_article_example() {
        let p = ViewSpec::default().resolve(None).unwrap();
        assert_eq!(p, ViewProfile::article());
        assert_eq!(p.alpha_rad, 1.0 / 1024.0);
        assert_eq!(p.alpha_rad, p.derived_alpha_rad(AlphaFrom::Uniform));
        assert_eq!(p.rays(), 786_432);
        assert!(p.validate().is_ok());
    }

    #[test]
    fn toml_fields_and_defaults() {
        let s = ViewSpec::from_toml_str(
            "width_px = 1920\nheight_px = 1080\nfov_deg = 40\nm = 32\nframe_ms = 16.7\n",
            "t.toml",
        )
        .unwrap();
        let p = s.resolve(None).unwrap();
        assert_eq!(p.screen_px, [1920, 1080]);
        assert!((p.beta_rad - 40f64.to_radians()).abs() < 1e-15);
        assert_eq!(p.m, 32.0);
        assert!((p.frame_s - 0.0167).abs() < 1e-15);
        // The screen changed and no alpha was given: corner derivation.
        assert_eq!(p.alpha_source, AlphaSource::Derived(AlphaFrom::Corner));
        assert_eq!(p.alpha_rad, p.derived_alpha_rad(AlphaFrom::Corner));
        assert_eq!(p.dmin_m, None);
    }

    #[test]
    fn flags_override_the_file() {
        let file =
            ViewSpec::from_toml_str("beta_rad = 0.5\nalpha_rad = 0.001\nm = 10", "f").unwrap();
        let flags = ViewSpec {
            fov_deg: Some(30.0),
            alpha_from: Some(AlphaFrom::Uniform),
            ..ViewSpec::default()
        };
        let p = file.overlay(&flags).resolve(None).unwrap();
        assert!((p.beta_rad - 30f64.to_radians()).abs() < 1e-15);
        assert_eq!(p.alpha_source, AlphaSource::Derived(AlphaFrom::Uniform));
        assert_eq!(p.m, 10.0);
    }

    #[test]
    fn dmin_explicit_or_from_formula_15() {
        let p = ViewSpec::default().resolve(Some(1.8)).unwrap();
        assert_eq!(p.dmin_source, Some(DminSource::FitToScreen));
        assert!((p.dmin_m.unwrap() - 2.286_43).abs() < 1e-5);
        let spec = ViewSpec {
            dmin_m: Some(2.0),
            ..ViewSpec::default()
        };
        let p = spec.resolve(Some(1.8)).unwrap();
        assert_eq!(
            (p.dmin_m, p.dmin_source),
            (Some(2.0), Some(DminSource::Explicit))
        );
        assert!((p.lmax_m().unwrap() - 1.953_125e-3).abs() < 1e-9);
    }

    #[test]
    fn bad_values_are_typed_errors() {
        let bad = |s: ViewSpec| s.resolve(None).unwrap_err();
        let e = bad(ViewSpec {
            width_px: Some(1023),
            ..Default::default()
        });
        assert!(
            matches!(
                e,
                ViewError::ScreenSize {
                    axis: "width",
                    value: 1023
                }
            ),
            "{e}"
        );
        let e = bad(ViewSpec {
            height_px: Some(0),
            ..Default::default()
        });
        assert!(matches!(
            e,
            ViewError::ScreenSize {
                axis: "height",
                value: 0
            }
        ));
        let e = bad(ViewSpec {
            beta_rad: Some(f64::NAN),
            ..Default::default()
        });
        assert!(matches!(
            e,
            ViewError::OutOfRange {
                name: "beta_rad",
                ..
            }
        ));
        let e = bad(ViewSpec {
            fov_deg: Some(180.0),
            ..Default::default()
        });
        assert!(matches!(
            e,
            ViewError::OutOfRange {
                name: "fov_deg",
                ..
            }
        ));
        let e = bad(ViewSpec {
            alpha_rad: Some(1.0),
            ..Default::default()
        });
        assert!(
            matches!(
                e,
                ViewError::OutOfRange {
                    name: "alpha_rad",
                    ..
                }
            ),
            "{e}"
        );
        let e = bad(ViewSpec {
            dmin_m: Some(-1.0),
            ..Default::default()
        });
        assert!(matches!(e, ViewError::OutOfRange { name: "dmin_m", .. }));
        let e = bad(ViewSpec {
            m: Some(1.0),
            ..Default::default()
        });
        assert!(matches!(e, ViewError::OutOfRange { name: "m", .. }));
        let e = bad(ViewSpec {
            frame_ms: Some(0.0),
            ..Default::default()
        });
        assert!(matches!(
            e,
            ViewError::OutOfRange {
                name: "frame_ms",
                ..
            }
        ));
        let e = ViewSpec::default()
            .resolve(Some(f64::INFINITY))
            .unwrap_err();
        assert!(matches!(e, ViewError::OutOfRange { .. }));
    }

    proptest::proptest! {
        #[test]
        fn toml_roundtrip_and_valid_resolve(
            w in proptest::option::of(1u32..2000),
            h in proptest::option::of(1u32..2000),
            beta in proptest::option::of(0.01f64..3.0),
            from in proptest::option::of(0usize..3),
            dmin in proptest::option::of(0.01f64..1e3),
            m in proptest::option::of(2.0f64..100.0),
        ) {
            let spec = ViewSpec {
                width_px: w.map(|x| 2 * x),
                height_px: h.map(|x| 2 * x),
                beta_rad: beta,
                alpha_from: from.map(|i| AlphaFrom::ALL[i]),
                dmin_m: dmin,
                m,
                ..ViewSpec::default()
            };
            let text = toml::to_string(&spec).unwrap();
            proptest::prop_assert_eq!(&ViewSpec::from_toml_str(&text, "p").unwrap(), &spec);
            // Every spec in range resolves to a profile that validates, and
            // a derived alpha is never above the centre spacing.
            let p = spec.resolve(None).unwrap();
            proptest::prop_assert!(p.validate().is_ok());
            proptest::prop_assert!(p.alpha_rad <= p.derived_alpha_rad(AlphaFrom::Centre) * (1.0 + 1e-12));
            // Laying a spec over itself changes nothing.
            proptest::prop_assert_eq!(spec.overlay(&spec), spec);
        }
    }

    #[test]
    fn bad_files_are_typed_errors() {
        let e = ViewSpec::from_toml_str("width_px = -4", "a.toml").unwrap_err();
        assert!(
            matches!(&e, ViewError::Toml { origin, .. } if origin == "a.toml"),
            "{e}"
        );
        let e = ViewSpec::from_toml_str("colour = 3", "a.toml").unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        let e = ViewSpec::from_toml_str("beta_rad = 0.5\nfov_deg = 30", "a.toml").unwrap_err();
        assert!(matches!(
            e,
            ViewError::Conflict {
                first: "beta_rad",
                ..
            }
        ));
        let e = ViewSpec::from_toml_str("alpha_from = \"edge\"", "a.toml").unwrap_err();
        assert!(matches!(e, ViewError::Toml { .. }));
        let e = ViewSpec::load(Path::new("/nonexistent/view.toml")).unwrap_err();
        assert!(matches!(e, ViewError::Io { .. }));
    }
}
