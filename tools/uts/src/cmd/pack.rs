//! `uts pack` (being written; see ARCHITECTURE.md).

use crate::error::{CmdError, CmdResult};

/// Flags of `uts pack`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `uts pack`.
pub fn run(_args: Args) -> CmdResult {
    Err(CmdError::Input(
        "`uts pack` is not available in this build yet".into(),
    ))
}
