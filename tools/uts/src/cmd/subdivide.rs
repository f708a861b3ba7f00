//! `uts subdivide` (being written; see ARCHITECTURE.md).

use crate::error::{CmdError, CmdResult};

/// Flags of `uts subdivide`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `uts subdivide`.
pub fn run(_args: Args) -> CmdResult {
    Err(CmdError::Input(
        "`uts subdivide` is not available in this build yet".into(),
    ))
}
