//! The CLI's error type: a message and the exit code it maps to.

use std::fmt;

/// What went wrong in a subcommand, and which exit code that means.
#[derive(Debug)]
pub enum CmdError {
    /// Bad input file or bad usage: exit code 2.
    Input(String),
    /// The command ran, but a check it was asked to make failed: exit code 1.
    CheckFailed(String),
}

impl CmdError {
    /// An input error from anything displayable (typically a library error).
    pub fn input(e: impl fmt::Display) -> CmdError {
        CmdError::Input(e.to_string())
    }

    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CmdError::Input(_) => 2,
            CmdError::CheckFailed(_) => 1,
        }
    }
}

impl fmt::Display for CmdError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CmdError::Input(m) => write!(f, "{m}"),
            CmdError::CheckFailed(m) => write!(f, "check failed: {m}"),
        }
    }
}

/// The result every subcommand returns.
pub type CmdResult = Result<std::process::ExitCode, CmdError>;
