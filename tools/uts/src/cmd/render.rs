//! `uts render` (being written; see ARCHITECTURE.md).

use crate::error::{CmdError, CmdResult};

/// Flags of `uts render`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `uts render`.
pub fn run(_args: Args) -> CmdResult {
    Err(CmdError::Input(
        "`uts render` is not available in this build yet".into(),
    ))
}
