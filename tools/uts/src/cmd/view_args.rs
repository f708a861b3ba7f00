//! Flags shared by every subcommand that needs a view profile
//! (`--view FILE` and the individual overrides), resolved into a
//! [`uts_view::ViewProfile`].
//!
//! Use it with `#[command(flatten)] view: ViewArgs` and call
//! [`ViewArgs::resolve`]. Layers: the built-in article example, then the
//! TOML file of `--view`, then the flags (a flag overrides the file). With
//! no option at all the profile is the article's: 1024 x 768,
//! `beta = 0.75 rad`, `alpha = 1/1024 rad`, `M = 25`, 33 ms. When a file or a
//! flag changes the screen or the view angle without giving alpha, alpha is
//! derived from the screen corners (`--alpha-from corner`, the default
//! derivation), because the ray spacing is smallest there (between cos^2 and
//! cos of the off-axis angle times the centre spacing) and only then does
//! every triangle meet at most one ray;
//! see `uts_view::profile` for the TOML fields.

use std::path::PathBuf;

use uts_view::{AlphaFrom, ViewProfile, ViewSpec};

use crate::error::CmdError;

/// The name `uts_view` gives the object size in its range errors.
const OBJECT_SIZE: &str = "object size l_TS";

/// How alpha is derived from the screen (`--alpha-from`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum AlphaFromArg {
    /// beta / min(width, height): the article's derivation (1/1024 rad for its example).
    Uniform,
    /// The exact angle between the two central rays.
    Centre,
    /// The smallest angle between neighbouring rays, at the screen corners (default derivation).
    Corner,
}

impl From<AlphaFromArg> for AlphaFrom {
    fn from(a: AlphaFromArg) -> AlphaFrom {
        match a {
            AlphaFromArg::Uniform => AlphaFrom::Uniform,
            AlphaFromArg::Centre => AlphaFrom::Centre,
            AlphaFromArg::Corner => AlphaFrom::Corner,
        }
    }
}

/// The view-profile flags.
#[derive(clap::Args, Clone, Debug, Default)]
#[command(
    next_help_heading = "View profile (default: the article's 1024x768, beta 0.75 rad, alpha 1/1024 rad, M 25, 33 ms)"
)]
pub struct ViewArgs {
    /// TOML view profile (fields: width_px, height_px, beta_rad | fov_deg,
    /// alpha_rad | alpha_from, dmin_m, m, frame_ms); flags override it.
    #[arg(long = "view", value_name = "FILE.toml")]
    pub view_file: Option<PathBuf>,
    /// Screen width, pixels (even).
    #[arg(long, value_name = "PX")]
    pub width: Option<u32>,
    /// Screen height, pixels (even).
    #[arg(long, value_name = "PX")]
    pub height: Option<u32>,
    /// Smallest view angle beta (spans the shorter screen side), degrees.
    #[arg(
        long,
        value_name = "DEG",
        conflicts_with = "beta_rad",
        allow_negative_numbers = true
    )]
    pub fov_deg: Option<f64>,
    /// Smallest view angle beta, radians.
    #[arg(long, value_name = "RAD", allow_negative_numbers = true)]
    pub beta_rad: Option<f64>,
    /// Allowed angular error alpha, radians.
    #[arg(
        long,
        value_name = "RAD",
        conflicts_with = "alpha_from",
        allow_negative_numbers = true
    )]
    pub alpha_rad: Option<f64>,
    /// Derive alpha from the screen.
    #[arg(long, value_enum, value_name = "HOW")]
    pub alpha_from: Option<AlphaFromArg>,
    /// Minimal viewing distance Dmin, metres (default: formula (15), the
    /// distance at which the object fits the smallest view angle).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub dmin_m: Option<f64>,
    /// Positioning coefficient M of (17): LSB steps per Lmax.
    #[arg(long = "m", value_name = "M", allow_negative_numbers = true)]
    pub m: Option<f64>,
    /// Frame period, milliseconds.
    #[arg(long, value_name = "MS", allow_negative_numbers = true)]
    pub frame_ms: Option<f64>,
}

impl ViewArgs {
    /// The flags as one profile layer.
    pub fn flags_spec(&self) -> ViewSpec {
        ViewSpec {
            width_px: self.width,
            height_px: self.height,
            beta_rad: self.beta_rad,
            fov_deg: self.fov_deg,
            alpha_rad: self.alpha_rad,
            alpha_from: self.alpha_from.map(AlphaFrom::from),
            dmin_m: self.dmin_m,
            m: self.m,
            frame_ms: self.frame_ms,
        }
    }

    /// The file layer (empty without `--view`) with the flags laid over it.
    pub fn spec(&self) -> Result<ViewSpec, CmdError> {
        let file = match &self.view_file {
            Some(path) => ViewSpec::load(path).map_err(CmdError::input)?,
            None => ViewSpec::default(),
        };
        let flags = self.flags_spec();
        flags.check_conflicts("flags").map_err(CmdError::input)?;
        Ok(file.overlay(&flags))
    }

    /// The validated profile. `object_size_m` is the object's largest linear
    /// size `l_TS` in metres, used for `Dmin` by (15) when no `Dmin` is given.
    /// Every problem is a [`CmdError::Input`] (exit code 2).
    pub fn resolve(&self, object_size_m: Option<f64>) -> Result<ViewProfile, CmdError> {
        self.spec()?.resolve(object_size_m).map_err(CmdError::input)
    }

    /// [`ViewArgs::resolve`] for the object of the mesh file `input`: an
    /// object size out of range is the file's problem, so the message names
    /// the file (the other errors are the flags' or the profile file's).
    pub fn resolve_for(
        &self,
        input: &std::path::Path,
        object_size_m: f64,
    ) -> Result<ViewProfile, CmdError> {
        self.spec()?
            .resolve(Some(object_size_m))
            .map_err(|e| match e {
                uts_view::ViewError::OutOfRange { name, .. } if name == OBJECT_SIZE => {
                    CmdError::Input(format!(
                        "{}: {e} (the size of the object its vertices span)",
                        input.display()
                    ))
                }
                e => CmdError::input(e),
            })
    }
}
