//! One module per subcommand: flag parsing and a call into the libraries.

pub mod budget;
pub mod budget_verify;
pub mod cost;
pub mod demo;
pub mod info;
pub mod info_uts;
pub mod pack;
pub mod render;
pub mod subdivide;
pub mod unpack;
pub mod view_args;
