//! `uts budget`: the bit, memory and bandwidth budget of method.md §4-§5.
//!
//! Modes (one per branch of [`run`]):
//! - no input: the article's Tables 1 and 2 recomputed beside the printed
//!   values, plus the article example's bit widths;
//! - `--size-m L --area-m2 S`: the budget of an object given by numbers;
//! - `MESH`: the budget of a mesh file (size, area, longest edge from the file).
//!
//! All numbers come from `uts_view`; this file only parses flags, reads the
//! mesh and prints.
//!
//! `--json` prints one object. Tables mode: `mode = "tables"`, `table1`
//! (`uts_view::tables::Table1`), `table2` (`Table2`), `article_example` (a
//! `uts_view::Budget`), `article_example_verdict`, `flagged` (one line per
//! disagreeing cell). Mesh and object modes: `mode = "mesh" | "object"`,
//! `file`, `profile` (`ViewProfile`), `alpha_derivations`, `mesh` (counts and
//! longest edge, mesh mode only), `budget` (`Budget`), `record_verdict`,
//! `subdivision` (mesh mode only). Every printed cell is
//! `{printed, printed_value, printed_unit, computed, rel_diff, agreement}`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde::Serialize;
use uts_view::tables::{self, Agreement, Cell, Table1, Table2};
use uts_view::{
    AlphaFrom, Budget, DminSource, ObjectSize, SubdivisionEstimate, ViewProfile, ViewSpec, MB_BYTES,
};

use crate::cmd::view_args::ViewArgs;
use crate::error::{CmdError, CmdResult};

const EXAMPLES: &str = "\
Examples:
  uts budget                                  Tables 1 and 2 recomputed beside the printed values
  uts budget --json                           the same as one JSON object
  uts budget bunny.obj                        budget of a mesh on the article's screen, Dmin by (15)
  uts budget bunny.obj --dmin-m 0.5 --m 32    ... at 0.5 m with M = 32
  uts budget suzanne.obj --view hd.toml       ... for a profile file (flags override it)
  uts budget --size-m 1.8 --area-m2 1.8 --dmin-m 2   an object given by numbers

A view profile file (TOML; every field optional):
  width_px = 1920
  height_px = 1080
  fov_deg = 40            # or beta_rad; the smallest view angle
  alpha_from = \"corner\"   # or alpha_rad = 0.0005; uniform | centre | corner
  dmin_m = 3.0
  m = 25
  frame_ms = 16.7";

/// Bit, memory and bandwidth budget of the method (formulas (1), (15)-(20)):
/// the article's Tables 1 and 2 recomputed, or what a mesh or an object needs.
#[derive(clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Mesh file (OBJ, PLY, STL, glTF, GLB). Without it (and without
    /// --size-m), prints the article's Tables 1 and 2 recomputed.
    #[arg(value_name = "MESH")]
    pub mesh: Option<PathBuf>,

    /// Largest linear size l_TS of an object given by numbers, metres.
    #[arg(
        long,
        value_name = "M",
        requires = "area_m2",
        conflicts_with = "mesh",
        allow_negative_numbers = true
    )]
    pub size_m: Option<f64>,

    /// Surface area S of an object given by numbers, square metres.
    #[arg(
        long,
        value_name = "M2",
        requires = "size_m",
        allow_negative_numbers = true
    )]
    pub area_m2: Option<f64>,

    /// Print everything as one JSON object.
    #[arg(long)]
    pub json: bool,

    /// View profile (applies to MESH and --size-m).
    #[command(flatten)]
    pub view: ViewArgs,

    /// Verify a packed file against the budget its view profile declares
    /// (see `budget_verify`): bits per field, escapes, memory, bandwidth, buses.
    #[arg(long, value_name = "IN.uts", conflicts_with_all = ["mesh", "size_m"])]
    pub verify: Option<PathBuf>,

    /// With --verify: exit code 1 when the file exceeds its declared budget.
    #[arg(long, requires = "verify")]
    pub strict: bool,
}

/// Runs `uts budget`.
pub fn run(args: Args) -> CmdResult {
    if let Some(path) = &args.verify {
        return crate::cmd::budget_verify::run(path, args.json, args.strict);
    }
    if let Some(path) = &args.mesh {
        return run_mesh(path, &args);
    }
    if let (Some(l), Some(s)) = (args.size_m, args.area_m2) {
        return run_object(ObjectSize::new(l, s), &args);
    }
    run_tables(&args)
}

/// The JSON of the no-input mode.
#[derive(Serialize)]
struct TablesReport {
    mode: &'static str,
    table1: Table1,
    table2: Table2,
    article_example: Budget,
    article_example_verdict: String,
    flagged: Vec<String>,
}

fn run_tables(args: &Args) -> CmdResult {
    if args.view.view_file.is_some() || args.view.flags_spec() != ViewSpec::default() {
        return Err(CmdError::Input(
            "view options apply to a MESH or to --size-m/--area-m2; the tables use the article's \
             own profile (run `uts budget --help`)"
                .into(),
        ));
    }
    let t1 = tables::table1();
    let t2 = tables::table2();
    let example = article_example()?;
    let flagged = flagged_cells(&t1, &t2);
    let report = TablesReport {
        mode: "tables",
        article_example_verdict: example.record.verdict(),
        table1: t1,
        table2: t2,
        article_example: example,
        flagged,
    };
    if args.json {
        print_json(&report)?;
    } else {
        print!("{}", render_tables(&report));
    }
    Ok(ExitCode::SUCCESS)
}

/// The article's bit-width example: the human of Table 2 at Dmin = 2 m on
/// the built-in screen, at the limit of (15) (its size just fills beta).
fn article_example() -> Result<Budget, CmdError> {
    let profile = ViewProfile::article()
        .with_dmin_m(2.0)
        .map_err(CmdError::input)?;
    let l_ts = 2.0 * 2.0 * (0.5 * profile.beta_rad).tan();
    Budget::compute(&profile, &ObjectSize::new(l_ts, 1.8)).map_err(CmdError::input)
}

fn flagged_cells(t1: &Table1, t2: &Table2) -> Vec<String> {
    let mut out = Vec::new();
    let mut flag = |what: String, c: &Cell| {
        if !c.agrees() {
            out.push(format!(
                "{what}: printed {}, computed {} ({})",
                c.printed,
                cell_columns(c)[1],
                pct(c.rel_diff)
            ));
        }
    };
    for r in &t1.rows {
        flag(format!("Table 1 {} N_t", r.bus.name), &r.n_t);
    }
    for o in &t2.objects {
        flag(format!("Table 2 {} N_t", o.name), &o.n_t);
        flag(
            format!("Table 2 {} B_data (from our N_t)", o.name),
            &o.b_data_mib_per_s,
        );
        flag(
            format!("Table 2 {} B_data (from printed N_t)", o.name),
            &o.b_data_mib_per_s_chained,
        );
        for r in &o.rows {
            let at = format!("Table 2 {} D = {} m N_sub = {}", o.name, r.d_m, r.n_sub);
            flag(format!("{at} sigma %"), &r.sigma_pct);
            flag(format!("{at} N_t^max (from our N_t)"), &r.n_t_max);
            flag(
                format!("{at} N_t^max (4^k x printed N_t)"),
                &r.n_t_max_chained,
            );
        }
    }
    out
}

fn render_tables(r: &TablesReport) -> String {
    let mut s = String::new();
    let t1 = &r.table1;
    let _ = writeln!(
        s,
        "Table 1: triangles per frame a bus carries, N_t = B * T_frame / VT (20)\n  \
         T_frame = {} ms, VT = {} bytes (the text's 16 bits), MB = 10^6 bytes",
        t1.frame_s * 1e3,
        t1.bytes_per_triangle
    );
    let rows1: Vec<Vec<String>> = t1
        .rows
        .iter()
        .map(|row| {
            let mut v = vec![row.bus.name.to_string(), format!("{}", row.mb_per_s)];
            v.extend(cell_columns(&row.n_t));
            v.push(sci(row.n_t_at_4_bytes));
            v
        })
        .collect();
    s.push_str(&table(
        &[
            "bus",
            "MB/s",
            "N_t printed",
            "N_t computed",
            "rel diff",
            "agrees",
            "N_t at 4 B",
        ],
        &rows1,
    ));

    let t2 = &r.table2;
    let _ = writeln!(
        s,
        "\nTable 2: per object, screen {}x{} (R = {} rays), alpha = 1/{} rad, T_frame = {} ms\n  \
         N_t = S / S_t (19) over the whole area S with Lmax by (1);\n  \
         B_data = N_t * {} bytes / T_frame in MiB/s (Table 2 assumes {} bytes per triangle \
         although the text says VT = 2 bytes; its MB is 2^20 bytes)",
        t2.profile.screen_px[0],
        t2.profile.screen_px[1],
        t2.rays,
        (1.0 / t2.profile.alpha_rad).round(),
        t2.profile.frame_s * 1e3,
        t2.bytes_per_triangle,
        t2.bytes_per_triangle
    );
    let rows2: Vec<Vec<String>> = t2
        .objects
        .iter()
        .flat_map(|o| {
            [
                obj_row(o.name, o.area_m2, o.dmin_m, o.lmax_m, "N_t", &o.n_t),
                obj_row(
                    "",
                    o.area_m2,
                    o.dmin_m,
                    o.lmax_m,
                    "B_data MiB/s (our N_t)",
                    &o.b_data_mib_per_s,
                ),
                obj_row(
                    "",
                    o.area_m2,
                    o.dmin_m,
                    o.lmax_m,
                    "B_data MiB/s (printed N_t)",
                    &o.b_data_mib_per_s_chained,
                ),
            ]
        })
        .collect();
    s.push_str(&table(
        &[
            "object", "S m^2", "Dmin m", "Lmax mm", "quantity", "printed", "computed", "rel diff",
            "agrees",
        ],
        &rows2,
    ));
    for o in &t2.objects {
        let _ = writeln!(
            s,
            "  {}: visible quarter only would give N_t = {} (not the printed value); \
             at the text's 2 bytes B_data = {:.2} MB/s",
            o.name,
            sci(o.n_t_visible_quarter),
            o.b_data_mb_per_s_at_2_bytes
        );
    }

    let _ = writeln!(
        s,
        "\nTable 2, distance rows. sigma = 0.25 S / (W H (2 D tan(alpha/2))^2), screen area {:.3} D^2;\n  \
         'implied' = the screen area per D^2 that the printed sigma needs.\n  \
         Sierpinski levels k = max(0, ceil(log2(sqrt(N_sub) Dmin / D))) by (13): each level halves\n  \
         edges and multiplies triangles by 4; N_t^max = N_t 4^k; continuous bound N_t max(1, N_sub (Dmin/D)^2)",
        t2.model_screen_area_per_d2
    );
    let rows3: Vec<Vec<String>> = t2
        .objects
        .iter()
        .flat_map(|o| {
            o.rows.iter().map(move |row| {
                vec![
                    o.name.to_string(),
                    format!("{}", row.d_m),
                    format!("{}", row.n_sub),
                    row.sigma_pct.printed.to_string(),
                    format!("{:.1}", row.sigma_pct.computed),
                    format!("{:.3}", row.implied_screen_area_per_d2),
                    format!("{}", row.sierpinski_levels),
                    row.n_t_max.printed.to_string(),
                    sci(row.n_t_max.computed),
                    pct(row.n_t_max.rel_diff),
                    agreement(row.n_t_max.agreement).to_string(),
                    sci(row.n_t_max_chained.computed),
                    pct(row.n_t_max_chained.rel_diff),
                    agreement(row.n_t_max_chained.agreement).to_string(),
                    sci(row.n_t_max_continuous),
                ]
            })
        })
        .collect();
    s.push_str(&table(
        &[
            "object",
            "D m",
            "N_sub",
            "sigma% printed",
            "sigma% model",
            "implied",
            "k",
            "N_t^max printed",
            "our N_t 4^k",
            "rel diff",
            "agrees",
            "printed N_t 4^k",
            "rel diff",
            "agrees",
            "continuous",
        ],
        &rows3,
    ));

    let _ = writeln!(
        s,
        "\nObjects per frame on each bus (the article concludes: about 100)"
    );
    let rows4: Vec<Vec<String>> = tables::table1()
        .rows
        .iter()
        .enumerate()
        .map(|(i, row)| {
            let mut v = vec![row.bus.name.to_string()];
            for o in &t2.objects {
                v.push(format!("{}", o.objects_per_bus[i].at_2_bytes));
                v.push(format!("{}", o.objects_per_bus[i].at_4_bytes));
            }
            v
        })
        .collect();
    let heads: Vec<String> = std::iter::once("bus".to_string())
        .chain(
            t2.objects
                .iter()
                .flat_map(|o| [format!("{} at 2 B", o.name), format!("{} at 4 B", o.name)]),
        )
        .collect();
    let heads: Vec<&str> = heads.iter().map(String::as_str).collect();
    s.push_str(&table(&heads, &rows4));

    let e = &r.article_example;
    let _ = writeln!(
        s,
        "\nThe article's bit-width example (human, Dmin = {} m, l_TS = {:.4} m fills beta by (15)):\n  \
         Lmax = {:.4} mm, dl = Lmax / M = {:.4} mm (M = {})\n  \
         n_vertex = ceil(log2(l_TS / dl)) = {} (16)   n_offset = ceil(log2(Lmax / dl)) = {} (18)\n  \
         16-bit record for a signed 3-D offset plus strip control? {}",
        e.dmin_m,
        e.object.l_ts_m,
        e.lmax_m * 1e3,
        e.dl_m * 1e3,
        e.m,
        e.n_vertex_bits,
        e.n_offset_bits,
        r.article_example_verdict
    );
    let _ = writeln!(s, "\nFlagged cells ({}):", r.flagged.len());
    for f in &r.flagged {
        let _ = writeln!(s, "  {f}");
    }
    s
}

fn obj_row(name: &str, area: f64, dmin: f64, lmax: f64, what: &str, c: &Cell) -> Vec<String> {
    let first = !name.is_empty();
    let mut v = vec![
        name.to_string(),
        if first {
            format!("{area}")
        } else {
            String::new()
        },
        if first {
            format!("{dmin}")
        } else {
            String::new()
        },
        if first {
            format!("{:.4}", lmax * 1e3)
        } else {
            String::new()
        },
        what.to_string(),
    ];
    v.extend(cell_columns(c));
    v
}

fn cell_columns(c: &Cell) -> Vec<String> {
    let computed = if c.printed_value.abs() >= 1e4 {
        sci(c.computed)
    } else {
        format!("{:.2}", c.computed)
    };
    vec![
        c.printed.to_string(),
        computed,
        pct(c.rel_diff),
        agreement(c.agreement).to_string(),
    ]
}

fn agreement(a: Agreement) -> &'static str {
    match a {
        Agreement::Rounded => "yes",
        Agreement::Truncated => "truncated",
        Agreement::Disagrees => "NO",
    }
}

/// The JSON of the mesh and object modes.
#[derive(Serialize)]
struct ObjectReport {
    mode: &'static str,
    file: Option<String>,
    profile: ViewProfile,
    alpha_derivations: AlphaDerivations,
    mesh: Option<MeshFacts>,
    budget: Budget,
    record_verdict: String,
    subdivision: Option<SubdivisionEstimate>,
}

/// The three derivations of alpha for the profile's screen, radians.
#[derive(Serialize)]
struct AlphaDerivations {
    uniform_rad: f64,
    centre_rad: f64,
    corner_rad: f64,
}

/// What the mesh file itself contributes.
#[derive(Serialize)]
struct MeshFacts {
    vertices: usize,
    triangles: usize,
    used_vertices: usize,
    max_edge_m: f64,
}

fn run_mesh(path: &Path, args: &Args) -> CmdResult {
    let mesh = uts_io::read_mesh(path).map_err(CmdError::input)?;
    let mut used = vec![false; mesh.positions.len()];
    let mut max_edge_m: f64 = 0.0;
    for t in 0..mesh.triangles.len() {
        let c = mesh.corners_f64(t);
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            max_edge_m = max_edge_m.max((c[a] - c[b]).length());
        }
        for &i in &mesh.triangles[t] {
            used[i as usize] = true;
        }
    }
    let points: Vec<[f64; 3]> = mesh
        .positions
        .iter()
        .zip(&used)
        .filter(|(_, &u)| u)
        .map(|(p, _)| p.as_dvec3().to_array())
        .collect();
    let area = mesh.area_m2();
    let object = ObjectSize::from_points(&points, area).ok_or_else(|| {
        CmdError::Input(format!(
            "{}: the mesh has no finite vertex in use",
            path.display()
        ))
    })?;
    if !(object.l_ts_m > 0.0 && area > 0.0) {
        return Err(CmdError::Input(format!(
            "{}: the mesh is flat or a point (size {} m, area {} m^2); a budget needs a positive size and area",
            path.display(),
            object.l_ts_m,
            area
        )));
    }
    let facts = MeshFacts {
        vertices: mesh.vertex_count(),
        triangles: mesh.triangle_count(),
        used_vertices: points.len(),
        max_edge_m,
    };
    report_object(object, Some(path), Some(facts), args)
}

fn run_object(object: ObjectSize, args: &Args) -> CmdResult {
    report_object(object, None, None, args)
}

fn report_object(
    object: ObjectSize,
    path: Option<&Path>,
    mesh: Option<MeshFacts>,
    args: &Args,
) -> CmdResult {
    let l = object.l_ts_m;
    if !(l.is_finite() && l > 0.0) {
        return Err(CmdError::Input(format!(
            "--size-m {l}: the size must be positive and finite"
        )));
    }
    if !(object.area_m2.is_finite() && object.area_m2 > 0.0) {
        return Err(CmdError::Input(format!(
            "--area-m2 {}: the area must be positive and finite",
            object.area_m2
        )));
    }
    let profile = args.view.resolve(Some(l))?;
    let budget = Budget::compute(&profile, &object).map_err(CmdError::input)?;
    let subdivision = mesh
        .as_ref()
        .map(|m| budget.subdivision_estimate(m.max_edge_m, m.triangles));
    let report = ObjectReport {
        mode: if path.is_some() { "mesh" } else { "object" },
        file: path.map(|p| p.display().to_string()),
        record_verdict: budget.record.verdict(),
        alpha_derivations: AlphaDerivations {
            uniform_rad: profile.derived_alpha_rad(AlphaFrom::Uniform),
            centre_rad: profile.derived_alpha_rad(AlphaFrom::Centre),
            corner_rad: profile.derived_alpha_rad(AlphaFrom::Corner),
        },
        profile,
        mesh,
        budget,
        subdivision,
    };
    if args.json {
        print_json(&report)?;
    } else {
        print!("{}", render_object(&report));
    }
    Ok(ExitCode::SUCCESS)
}

fn render_object(r: &ObjectReport) -> String {
    let p = &r.profile;
    let b = &r.budget;
    let mut rows: Vec<Vec<String>> = Vec::new();
    let mut row =
        |q: &str, v: String, note: &str| rows.push(vec![q.to_string(), v, note.to_string()]);
    if let Some(f) = &r.file {
        row("file", f.clone(), "");
    }
    row(
        "screen",
        format!("{} x {} px", p.screen_px[0], p.screen_px[1]),
        &format!("{} rays", p.rays()),
    );
    row(
        "beta",
        format!("{:.6} rad", p.beta_rad),
        &format!("{:.3} deg, smallest view angle", p.beta_rad.to_degrees()),
    );
    row(
        "alpha",
        format!("{:.6e} rad", p.alpha_rad),
        &format!("from {}", alpha_source(p)),
    );
    let ad = &r.alpha_derivations;
    row(
        "alpha by screen",
        format!(
            "{:.4e} / {:.4e} / {:.4e}",
            ad.uniform_rad, ad.centre_rad, ad.corner_rad
        ),
        "uniform / centre / corner (--alpha-from); corner is the smallest",
    );
    row("M", format!("{}", p.m), "positioning coefficient (17)");
    row("T_frame", format!("{} ms", p.frame_s * 1e3), "");
    if let Some(m) = &r.mesh {
        row(
            "triangles",
            format!("{}", m.triangles),
            &format!("{} vertices, {} used", m.vertices, m.used_vertices),
        );
    }
    let o = &b.object;
    let l_note = if o.extent_m.is_some() {
        "largest linear size (diameter estimate)"
    } else {
        "largest linear size (given)"
    };
    row("l_TS", format!("{:.6} m", o.l_ts_m), l_note);
    if let (Some(e), Some(d)) = (o.extent_m, o.aabb_diagonal_m) {
        row(
            "extent",
            format!("{:.6} x {:.6} x {:.6} m", e[0], e[1], e[2]),
            &format!("box diagonal {d:.6} m"),
        );
    }
    row("area S", format!("{:.6} m^2", o.area_m2), "");
    row(
        "Dmin",
        format!("{:.6} m", b.dmin_m),
        match b.dmin_source {
            DminSource::Explicit => "given",
            DminSource::FitToScreen => "(15): the object fits beta",
        },
    );
    row(
        "Lmax",
        format!("{:.6e} m", b.lmax_m),
        "(1) longest edge allowed",
    );
    row(
        "dl",
        format!("{:.6e} m", b.dl_m),
        "(17) LSB weight = Lmax / M",
    );
    row(
        "n_vertex",
        format!("{} bits", b.n_vertex_bits),
        "(16) ceil(log2(l_TS / dl))",
    );
    if let Some(ax) = b.axis_lattice_bits {
        row(
            "axis bits",
            format!("{} / {} / {}", ax[0], ax[1], ax[2]),
            "x / y / z lattice values of the extent",
        );
    }
    row(
        "n_offset",
        format!("{} bits", b.n_offset_bits),
        "(18) magnitude, ceil(log2 M)",
    );
    row(
        "signed component",
        format!("{} bits", b.record.signed_component_bits),
        &format!(
            "+-{} LSB after snapping both ends",
            b.record.component_max_lsb
        ),
    );
    row(
        "strip control",
        format!("{} bit", b.record.strip_control_bits),
        "which shared edge the next triangle uses",
    );
    row(
        "record needed",
        format!("{} bits", b.record.needed_bits),
        &format!("article: 16 (3 x {} + 1)", b.record.magnitude_bits),
    );
    row(
        "strip start",
        format!("{} bits", b.base_triangle_bits),
        "base triangle V1 V2 V3 = 9 n_vertex",
    );
    row(
        "ideal N_t",
        sci(b.ideal_triangles),
        "(19) S / ((sqrt 3 / 4) Lmax^2)",
    );
    if let Some(sd) = &r.subdivision {
        row(
            "longest edge",
            format!("{:.6e} m", sd.max_edge_m),
            &if sd.is_ultimate {
                "already at most Lmax: the mesh is ultimate".to_string()
            } else {
                format!(
                    "{} midpoint levels -> {} triangles ({:.2} x ideal)",
                    sd.levels,
                    sci(sd.triangles_after),
                    sd.ratio_to_ideal
                )
            },
        );
    }
    let mut s = table_aligned(&["quantity", "value", "note"], &rows, false);
    let _ = writeln!(s, "\n16-bit record? {}", r.record_verdict);

    let _ = writeln!(
        s,
        "\nPacked form of N_t = {} records (strip starts extra) and bandwidth (20)",
        sci(b.ideal_triangles)
    );
    let rows2: Vec<Vec<String>> = b
        .layouts
        .iter()
        .map(|l| {
            vec![
                l.layout.to_string(),
                format!("{}", l.record_bits),
                format!("{:.3}", l.records_bytes / MB_BYTES),
                format!("{:.2}", l.bandwidth_mb_per_s),
                format!("{:.2}", l.bandwidth_mib_per_s),
            ]
        })
        .collect();
    s.push_str(&table(
        &["layout", "bits/tri", "MB per frame", "MB/s", "MiB/s"],
        &rows2,
    ));

    let _ = writeln!(s, "\nSuch objects per frame on each bus of Table 1");
    let mut heads = vec!["bus".to_string(), "MB/s".to_string()];
    heads.extend(b.layouts.iter().map(|l| l.layout.to_string()));
    let heads: Vec<&str> = heads.iter().map(String::as_str).collect();
    let rows3: Vec<Vec<String>> = (0..b.layouts[0].buses.len())
        .map(|i| {
            let bus = &b.layouts[0].buses[i];
            let mut v = vec![
                bus.bus.to_string(),
                format!("{}", bus.bus_bytes_per_s / MB_BYTES),
            ];
            v.extend(
                b.layouts
                    .iter()
                    .map(|l| format!("{}", l.buses[i].objects_per_frame)),
            );
            v
        })
        .collect();
    s.push_str(&table(&heads, &rows3));
    s
}

fn alpha_source(p: &ViewProfile) -> String {
    match p.alpha_source {
        uts_view::AlphaSource::Explicit => "the options (explicit)".into(),
        uts_view::AlphaSource::Article => "the built-in article profile (1/1024 rad)".into(),
        uts_view::AlphaSource::Derived(f) => format!("the screen ({})", f.name()),
    }
}

fn print_json(v: &impl Serialize) -> Result<(), CmdError> {
    let text = serde_json::to_string_pretty(v)
        .map_err(|e| CmdError::Input(format!("cannot write JSON: {e}")))?;
    println!("{text}");
    Ok(())
}

/// A number in scientific notation with 4 significant digits (`1.090e6`).
fn sci(v: f64) -> String {
    format!("{v:.3e}")
}

/// A relative difference in percent with its sign.
fn pct(rel: f64) -> String {
    format!("{:+.2} %", 100.0 * rel)
}

/// An aligned text table: the first column left-aligned, the rest right-aligned.
fn table(headers: &[&str], rows: &[Vec<String>]) -> String {
    table_aligned(headers, rows, true)
}

/// An aligned text table; columns after the first are right-aligned when
/// `right` (numbers), else left-aligned (text).
fn table_aligned(headers: &[&str], rows: &[Vec<String>], right: bool) -> String {
    let n = headers.len();
    let mut w: Vec<usize> = headers.iter().map(|h| h.chars().count()).collect();
    for r in rows {
        for (i, c) in r.iter().enumerate().take(n) {
            w[i] = w[i].max(c.chars().count());
        }
    }
    let mut s = String::new();
    let line = |s: &mut String, cells: &[String]| {
        let mut l = String::from(" ");
        for (i, c) in cells.iter().enumerate().take(n) {
            if i == 0 {
                let _ = write!(l, " {c:<width$}", width = w[i]);
            } else if !right {
                let _ = write!(l, "  {c:<width$}", width = w[i]);
            } else {
                let _ = write!(l, "  {c:>width$}", width = w[i]);
            }
        }
        let _ = writeln!(s, "{}", l.trim_end());
    };
    line(
        &mut s,
        &headers.iter().map(|h| h.to_string()).collect::<Vec<_>>(),
    );
    let rule: Vec<String> = w.iter().map(|&k| "-".repeat(k)).collect();
    line(&mut s, &rule);
    for r in rows {
        line(&mut s, r);
    }
    s
}
