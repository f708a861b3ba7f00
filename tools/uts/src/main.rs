//! `uts`: the command line of the uts toolchain.
//!
//! Thin by design: every subcommand parses its flags into typed options and
//! calls library crates. Exit codes: 0 success, 1 a check failed,
//! 2 bad input or usage. A panic is a bug; it is caught, reported, and
//! mapped to exit code 2 rather than an abort.

mod cmd;
mod error;

use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::{Parser, Subcommand};

/// Ultimate triangulated surfaces: subdivide meshes until every triangle is
/// below a pixel, pack them as base triangles plus small offsets, verify the
/// bit budget, and render them by streaming.
#[derive(Parser)]
#[command(name = "uts", version, about, long_about = None, after_help = EXAMPLES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

const EXAMPLES: &str = "\
Examples:
  uts demo -o out/                 run the whole pipeline on a built-in mesh
  uts budget                       Tables 1 and 2 of the article, recomputed
  uts info bunny.obj --json        counts, bounds, closedness of a mesh
  uts subdivide bunny.obj -o bunny.ply --lmax 0.00025
  uts pack bunny.ply -o bunny.uts
  uts render bunny.uts -o bunny.png";

#[derive(Subcommand)]
enum Command {
    /// Run the pipeline on a built-in procedural mesh and write every output to a folder.
    Demo(cmd::demo::Args),
    /// Report counts, bounds, area, edge lengths and topology of a mesh or packed file.
    Info(cmd::info::Args),
    /// Bit, memory and bandwidth budget: the article's tables, a mesh's needs, or a packed file's use.
    Budget(cmd::budget::Args),
    /// Subdivide a mesh until every edge is at most Lmax (condition (1)).
    Subdivide(cmd::subdivide::Args),
    /// Pack a mesh into the UTS format (base triangles plus offset vectors).
    Pack(cmd::pack::Args),
    /// Decode a packed UTS file back into a mesh file.
    Unpack(cmd::unpack::Args),
    /// Render a packed file by streaming its triangles.
    Render(cmd::render::Args),
    /// Operation counts of the article's renderer against SaarCOR, counted and modelled; the special processor simulated.
    Cost(cmd::cost::Args),
}

/// Set when stdout was closed by the reader (`uts info x | head`): not an
/// error of uts, so the process ends quietly with success, as ripgrep does.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

fn main() -> ExitCode {
    std::panic::set_hook(Box::new(|info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.contains("failed printing to stdout") && msg.contains("Broken pipe") {
            STDOUT_CLOSED.store(true, Ordering::SeqCst);
            return;
        }
        eprintln!("uts: internal error (a bug, please report it): {info}");
    }));
    let cli = Cli::parse();
    let result = std::panic::catch_unwind(move || match cli.command {
        Command::Demo(a) => cmd::demo::run(a),
        Command::Info(a) => cmd::info::run(a),
        Command::Budget(a) => cmd::budget::run(a),
        Command::Subdivide(a) => cmd::subdivide::run(a),
        Command::Pack(a) => cmd::pack::run(a),
        Command::Unpack(a) => cmd::unpack::run(a),
        Command::Render(a) => cmd::render::run(a),
        Command::Cost(a) => cmd::cost::run(a),
    });
    match result {
        Ok(Ok(code)) => code,
        Ok(Err(e)) => {
            eprintln!("uts: {e}");
            ExitCode::from(e.exit_code())
        }
        Err(_) if STDOUT_CLOSED.load(Ordering::SeqCst) => ExitCode::SUCCESS,
        Err(_) => ExitCode::from(2),
    }
}
