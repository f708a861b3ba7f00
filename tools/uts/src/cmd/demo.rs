//! `uts demo`: the main job on built-in inputs, no files needed.
//!
//! Writes two procedural meshes (a coarse icosphere with exact sphere normals
//! and a cube with split normals at its creases, like a file with hard edges
//! stores it) and runs each through every stage exactly as a user would, by
//! running this same executable's subcommands: `info`, `budget`,
//! `subdivide`, `pack` (both profiles), `budget --verify --strict`,
//! `unpack`, `render` (paper, exact, checked against the reference) and
//! `cost --measure`. Every step's JSON report is kept in the output folder
//! beside the files it made; a summary goes to stdout. Exit code 1 when a
//! step fails.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Instant;

use serde_json::Value;
use uts_mesh::{procedural, Mesh};

use crate::error::{CmdError, CmdResult};

const EXAMPLES: &str = "\
Examples:
  uts demo -o out/demo              run everything, outputs in out/demo
  uts demo -o out/demo --json       the summary as one JSON object

The view profile of the demo is a 320 x 240 screen with the article's
smallest view angle (0.75 rad) and M = 25; Dmin fits each object to the
screen by (15) and Lmax follows by (1).";

/// Flags of `uts demo`.
#[derive(clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Output folder (created if missing).
    #[arg(
        short = 'o',
        long = "output",
        value_name = "DIR",
        default_value = "out/demo"
    )]
    pub output: PathBuf,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// The demo's view flags: small enough that the whole demo runs in seconds.
const VIEW: [&str; 4] = ["--width", "320", "--height", "240"];

struct Step {
    name: String,
    args: Vec<String>,
    seconds: f64,
    ok: bool,
    report: Value,
    stderr: String,
}

fn run_step(dir: &Path, name: &str, args: &[String]) -> Result<Step, CmdError> {
    let exe = std::env::current_exe().map_err(CmdError::input)?;
    let t = Instant::now();
    let out = Command::new(exe)
        .args(args)
        .output()
        .map_err(|e| CmdError::Input(format!("cannot run step `{name}`: {e}")))?;
    let seconds = t.elapsed().as_secs_f64();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let report: Value = serde_json::from_str(stdout.trim()).unwrap_or(Value::Null);
    std::fs::write(
        dir.join(format!("{name}.json")),
        serde_json::to_string_pretty(&report).unwrap_or_default(),
    )
    .map_err(|e| CmdError::Input(format!("cannot write {}: {e}", dir.display())))?;
    Ok(Step {
        name: name.to_string(),
        args: args.to_vec(),
        seconds,
        ok: out.status.success(),
        report,
        stderr: String::from_utf8_lossy(&out.stderr).trim().to_string(),
    })
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn args(v: &[&str]) -> Vec<String> {
    v.iter().map(|a| a.to_string()).collect()
}

/// Picks a number from a JSON report by trying several key paths.
fn num(v: &Value, paths: &[&str]) -> Option<f64> {
    paths
        .iter()
        .find_map(|p| v.pointer(p).and_then(Value::as_f64))
}

fn fmt_num(x: Option<f64>) -> String {
    match x {
        Some(x) if x.fract() == 0.0 && x.abs() < 1e9 => format!("{x:.0}"),
        Some(x) if x.abs() >= 1e4 || (x != 0.0 && x.abs() < 1e-3) => format!("{x:.3e}"),
        Some(x) => format!("{x:.4}"),
        None => "-".into(),
    }
}

fn pipeline(dir: &Path, name: &str, mesh: &Mesh, steps: &mut Vec<Step>) -> Result<(), CmdError> {
    let input = dir.join(format!("{name}.ply"));
    uts_io::write_mesh(&input, mesh).map_err(CmdError::input)?;
    let uts_ply = dir.join(format!("{name}_uts.ply"));
    let packed = dir.join(format!("{name}.uts"));
    let packed_paper = dir.join(format!("{name}_paper.uts"));
    let unpacked = dir.join(format!("{name}_unpacked.ply"));
    let view: Vec<&str> = VIEW.to_vec();
    let with_view = |mut a: Vec<String>| {
        a.extend(view.iter().map(|s| s.to_string()));
        a
    };
    let plan: Vec<(String, Vec<String>)> = vec![
        (
            format!("{name}-1-info"),
            args(&["info", &s(&input), "--json"]),
        ),
        (
            format!("{name}-2-budget"),
            with_view(args(&["budget", &s(&input), "--json"])),
        ),
        (
            format!("{name}-3-subdivide"),
            with_view(args(&[
                "subdivide",
                &s(&input),
                "-o",
                &s(&uts_ply),
                "--json",
            ])),
        ),
        (
            format!("{name}-4-pack-compact"),
            with_view(args(&["pack", &s(&uts_ply), "-o", &s(&packed), "--json"])),
        ),
        (
            format!("{name}-5-pack-paper"),
            with_view(args(&[
                "pack",
                &s(&uts_ply),
                "-o",
                &s(&packed_paper),
                "--profile",
                "paper",
                "--json",
            ])),
        ),
        (
            format!("{name}-6-verify"),
            args(&["budget", "--verify", &s(&packed), "--strict", "--json"]),
        ),
        (
            format!("{name}-7-unpack"),
            args(&["unpack", &s(&packed), "-o", &s(&unpacked), "--json"]),
        ),
        (
            format!("{name}-8-render-paper"),
            args(&[
                "render",
                &s(&packed),
                "-o",
                &s(&dir.join(format!("{name}_paper.png"))),
                "--width",
                "320",
                "--height",
                "240",
                "--method",
                "paper",
                "--against-reference",
                "--depth",
                &s(&dir.join(format!("{name}_paper_depth.png"))),
                "--json",
            ]),
        ),
        (
            format!("{name}-9-render-exact"),
            args(&[
                "render",
                &s(&packed),
                "-o",
                &s(&dir.join(format!("{name}_exact.png"))),
                "--width",
                "320",
                "--height",
                "240",
                "--method",
                "exact",
                "--against-reference",
                "--json",
            ]),
        ),
        (
            format!("{name}-10-cost"),
            args(&["cost", "--measure", &s(&packed), "--json"]),
        ),
    ];
    for (step, a) in plan {
        steps.push(run_step(dir, &step, &a)?);
    }
    Ok(())
}

/// Runs `uts demo`.
pub fn run(args: Args) -> CmdResult {
    let dir = &args.output;
    std::fs::create_dir_all(dir)
        .map_err(|e| CmdError::Input(format!("cannot create {}: {e}", dir.display())))?;
    let mut steps = Vec::new();
    let t = Instant::now();
    pipeline(dir, "icosphere", &procedural::icosphere(1), &mut steps)?;
    pipeline(
        dir,
        "creased-cube",
        &procedural::cube_split_normals(),
        &mut steps,
    )?;
    let failed: Vec<&Step> = steps.iter().filter(|s| !s.ok).collect();
    let total_s = t.elapsed().as_secs_f64();
    if args.json {
        let v = serde_json::json!({
            "output": s(dir),
            "seconds": total_s,
            "steps": steps.iter().map(|st| serde_json::json!({
                "name": st.name, "args": st.args, "ok": st.ok,
                "seconds": st.seconds, "report": st.report,
                "stderr": st.stderr,
            })).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    } else {
        println!("uts demo: outputs in {}", dir.display());
        println!("{:<28} {:>4} {:>8}  key figures", "step", "ok", "seconds");
        for st in &steps {
            println!(
                "{:<28} {:>4} {:>8.3}  {}",
                st.name,
                if st.ok { "yes" } else { "NO" },
                st.seconds,
                key_figures(st)
            );
        }
        println!(
            "total {total_s:.2} s; every step's JSON report is in {}",
            dir.display()
        );
    }
    for st in &failed {
        eprintln!("uts demo: step {} failed: {}", st.name, st.stderr);
    }
    if failed.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        Err(CmdError::CheckFailed(format!(
            "{} demo step(s) failed",
            failed.len()
        )))
    }
}

/// A one-line digest of a step's report for the summary table.
fn key_figures(st: &Step) -> String {
    let r = &st.report;
    let kind = st.name.split('-').skip(2).collect::<Vec<_>>().join("-");
    let kind = kind.trim_start_matches(|c: char| c.is_ascii_digit() || c == '-');
    match kind {
        k if k.starts_with("info") => format!(
            "{} triangles, closed {}",
            fmt_num(num(r, &["/triangles"])),
            r.pointer("/closed").map_or("-".into(), |v| v.to_string())
        ),
        k if k.starts_with("budget") => format!(
            "Lmax {} m, n_vertex {}, n_offset {}",
            fmt_num(num(r, &["/budget/lmax_m"])),
            fmt_num(num(r, &["/budget/n_vertex_bits"])),
            fmt_num(num(r, &["/budget/n_offset_bits"]))
        ),
        k if k.starts_with("subdivide") => format!(
            "{} triangles, longest edge / Lmax {}",
            fmt_num(num(r, &["/output_triangles"])),
            fmt_num(num(r, &["/output/longest_edge_over_lmax"]))
        ),
        k if k.starts_with("pack") => format!(
            "{} bits/triangle, max error {} dl",
            fmt_num(num(r, &["/bits_per_triangle"])),
            fmt_num(num(r, &["/max_error_dl"]))
        ),
        k if k.starts_with("verify") => format!(
            "{} bits/triangle, {} edges over Lmax, {} escapes",
            fmt_num(num(r, &["/bits_per_triangle"])),
            fmt_num(num(r, &["/edges_over_lmax"])),
            fmt_num(num(r, &["/escapes"]))
        ),
        k if k.starts_with("unpack") => format!(
            "{} triangles, {} vertices",
            fmt_num(num(r, &["/triangles"])),
            fmt_num(num(r, &["/vertices"]))
        ),
        k if k.starts_with("render") => format!(
            "{} px covered, holes {}, spills {} (shares of the reference)",
            fmt_num(num(r, &["/pixels_covered"])),
            fmt_num(num(r, &["/accuracy/hole_share"])),
            fmt_num(num(r, &["/accuracy/spill_share"]))
        ),
        k if k.starts_with("cost") => format!(
            "K_op counted {}, modelled {} (against SaarCOR)",
            fmt_num(num(r, &["/measurements/0/k_op_counted/all"])),
            fmt_num(num(r, &["/measurements/0/k_op_model/all"]))
        ),
        _ => String::new(),
    }
}
