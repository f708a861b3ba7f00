//! Flags shared by every subcommand that needs a view profile
//! (`--view FILE` and the individual overrides). Owned by the view-system work.
