//! `uts budget --verify IN.uts [--strict]`: the bit budget a packed file
//! declares (its view profile through (1), (16), (17), (18)) against what
//! it uses, measured by decoding it; bandwidth per frame (20) and how many
//! such objects each bus of Table 1 carries per frame.

use std::fmt::Write as _;
use std::path::Path;
use std::process::ExitCode;

use serde::Serialize;
use uts_format::verify::{verify, BudgetReport};
use uts_view::TABLE1_BUSES;

use crate::error::{CmdError, CmdResult};

/// Appends one formatted line to a `String` (writing to a `String` cannot fail).
macro_rules! outln {
    ($o:ident, $($t:tt)*) => {{
        let _ = writeln!($o, $($t)*);
    }};
}

/// How many objects like this file one bus carries per frame.
#[derive(Serialize)]
pub struct BusObjects {
    /// Bus name (Table 1).
    pub bus: &'static str,
    /// Peak rate, bytes per second.
    pub bytes_per_s: f64,
    /// Objects of this file's size per frame.
    pub objects_per_frame: f64,
}

/// The full report.
#[derive(Serialize)]
pub struct VerifyReport {
    /// Input path.
    pub file: String,
    /// The measured budget.
    #[serde(flatten)]
    pub budget: BudgetReport,
    /// Frame period used for bandwidth, seconds.
    pub frame_period_s: f64,
    /// `view profile` or `article default (no view profile in the file)`.
    pub frame_period_source: &'static str,
    /// Bytes per second to send the object every frame (20).
    pub bandwidth_bytes_per_frame_period: f64,
    /// Objects per frame on each bus of Table 1.
    pub buses: Vec<BusObjects>,
    /// What exceeds the declared budget.
    pub violations: Vec<String>,
    /// True when nothing exceeds it.
    pub within_budget: bool,
}

/// Runs the verification; exit 1 with `strict` when over budget.
pub fn run(path: &Path, json: bool, strict: bool) -> CmdResult {
    let name = path.display().to_string();
    let file_bytes = std::fs::metadata(path)
        .map_err(|e| CmdError::Input(format!("cannot read {name}: {e}")))?
        .len();
    let f = std::fs::File::open(path)
        .map_err(|e| CmdError::Input(format!("cannot open {name}: {e}")))?;
    let budget = verify(std::io::BufReader::new(f), file_bytes)
        .map_err(|e| CmdError::Input(format!("{name}: {e}")))?;
    let (frame_s, src) = match &budget.header.view {
        Some(v) => (v.frame_period_s, "view profile"),
        None => (
            uts_view::profile::ARTICLE_FRAME_S,
            "article default (no view profile in the file)",
        ),
    };
    let bw = file_bytes as f64 / frame_s;
    let buses = TABLE1_BUSES
        .iter()
        .map(|b| BusObjects {
            bus: b.name,
            bytes_per_s: b.bytes_per_s,
            objects_per_frame: b.bytes_per_s / bw,
        })
        .collect();
    let violations = budget.violations();
    let r = VerifyReport {
        file: name,
        frame_period_s: frame_s,
        frame_period_source: src,
        bandwidth_bytes_per_frame_period: bw,
        buses,
        within_budget: violations.is_empty(),
        violations,
        budget,
    };
    let mut o = String::new();
    if json {
        outln!(
            o,
            "{}",
            serde_json::to_string_pretty(&r).map_err(CmdError::input)?
        );
    } else {
        let b = &r.budget;
        outln!(
            o,
            "{}: {} profile, {} triangles in {} blocks",
            r.file,
            b.header.profile.name(),
            b.triangles,
            b.blocks
        );
        if let Some(l) = b.lmax_condition1_m {
            outln!(
                o,
                "  Lmax: file {:.6e} m, view profile (1) {:.6e} m",
                b.header.lmax_m,
                l
            );
        } else {
            outln!(
                o,
                "  Lmax: file {:.6e} m (no view profile recorded)",
                b.header.lmax_m
            );
        }
        outln!(
            o,
            "  {:<42} {:>8} {:>10} {:>8}",
            "field",
            "formula",
            "called for",
            "used"
        );
        for f in &b.fields {
            outln!(
                o,
                "  {:<42} {:>8} {:>10.0} {:>8.3}",
                f.field,
                f.formula,
                f.called_for_bits,
                f.used_bits
            );
        }
        outln!(o,
            "  {:.3} bits/triangle ({:.3} payload), {:.3} bytes/triangle, {} escapes ({:.4} % of records)",
            b.bits_per_triangle, b.payload_bits_per_triangle, b.bytes_per_triangle, b.escapes, 100.0 * b.escape_fraction
        );
        outln!(
            o,
            "  longest decoded edge {:.2} LSB (M = {}), {} edges over Lmax",
            b.max_edge_lsb,
            b.header.m,
            b.edges_over_lmax
        );
        outln!(
            o,
            "  memory: {} B packed, {} B decoded, {} B largest decoded block",
            b.memory_packed_bytes,
            b.memory_decoded_bytes,
            b.max_block_decoded_bytes
        );
        outln!(
            o,
            "  bandwidth at {} s per frame ({}): {:.4e} B/s",
            r.frame_period_s,
            r.frame_period_source,
            bw
        );
        for bus in &r.buses {
            outln!(
                o,
                "    {:<24} {:>12.1} objects per frame",
                bus.bus,
                bus.objects_per_frame
            );
        }
        if r.violations.is_empty() {
            outln!(o, "  within the declared budget");
        } else {
            for v in &r.violations {
                outln!(o, "  OVER BUDGET: {v}");
            }
        }
    }
    crate::cmd::pack::print_stdout(o.trim_end_matches('\n'))?;
    if strict && !r.within_budget {
        return Err(CmdError::CheckFailed(format!(
            "{} exceeds its declared budget: {}",
            r.file,
            r.violations.join("; ")
        )));
    }
    Ok(ExitCode::SUCCESS)
}
