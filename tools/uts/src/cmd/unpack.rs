//! `uts unpack` (being written; see ARCHITECTURE.md).

use crate::error::{CmdError, CmdResult};

/// Flags of `uts unpack`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `uts unpack`.
pub fn run(_args: Args) -> CmdResult {
    Err(CmdError::Input(
        "`uts unpack` is not available in this build yet".into(),
    ))
}
