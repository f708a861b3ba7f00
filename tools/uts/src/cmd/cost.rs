//! `uts cost` (being written; see ARCHITECTURE.md).

use crate::error::{CmdError, CmdResult};

/// Flags of `uts cost`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `uts cost`.
pub fn run(_args: Args) -> CmdResult {
    Err(CmdError::Input(
        "`uts cost` is not available in this build yet".into(),
    ))
}
