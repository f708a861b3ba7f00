//! `uts demo` (being written; see ARCHITECTURE.md).

use crate::error::{CmdError, CmdResult};

/// Flags of `uts demo`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `uts demo`.
pub fn run(_args: Args) -> CmdResult {
    Err(CmdError::Input(
        "`uts demo` is not available in this build yet".into(),
    ))
}
