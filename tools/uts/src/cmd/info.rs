//! `uts info` (being written; see ARCHITECTURE.md).

use crate::error::{CmdError, CmdResult};

/// Flags of `uts info`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `uts info`.
pub fn run(_args: Args) -> CmdResult {
    Err(CmdError::Input(
        "`uts info` is not available in this build yet".into(),
    ))
}
