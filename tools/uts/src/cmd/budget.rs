//! `uts budget` (being written; see ARCHITECTURE.md).

use crate::error::{CmdError, CmdResult};

/// Flags of `uts budget`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `uts budget`.
pub fn run(_args: Args) -> CmdResult {
    Err(CmdError::Input(
        "`uts budget` is not available in this build yet".into(),
    ))
}
