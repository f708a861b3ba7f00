//! `uts subdivide`: subdivide a mesh until every edge is at most Lmax
//! (condition (1)), with a normal-based scheme, or every object of a scene
//! file to its own Lmax. Flags are parsed here; the work is
//! `uts_subdiv::subdivide`, the files `uts_io`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use serde::Serialize;
use uts_subdiv::scene::{self, Scene};
use uts_subdiv::{NonManifoldPolicy, NormalSource, Scheme, SubdivOptions, SubdivReport};

use crate::cmd::view_args::ViewArgs;
use crate::error::{CmdError, CmdResult};

const EXAMPLES: &str = "\
Examples:
  uts subdivide bunny.obj -o bunny.ply --lmax 0.00025
      every output edge at most 0.25 mm, default scheme (arc)
  uts subdivide spot.obj -o spot.ply --dmin-m 2 --width 1920 --height 1080 --fov-deg 45
      Lmax from condition (1) for that screen and nearest distance
  uts subdivide box.gltf -o box.glb --lmax 0.05 --scheme pn-aen --json
  uts subdivide fandisk.obj -o f.ply --lmax 0.01 --crease-angle 40
  uts subdivide --scene scene.toml --json
      every object of a scene to its own Lmax (objects already fine enough are copied)

Schemes: arc (default: circular-arc edges, reproduces spheres), pn, pn-aen (crack-free
PN), phong, linear (flat midpoint baseline), loop (uniform Loop baseline).
Without --lmax, Lmax = 2 Dmin tan(alpha/2) from the view profile; Dmin defaults to
formula (15) (the object fills the smallest view angle).
The predicted output triangle count is checked against --max-triangles before any
output is allocated (exit code 2 with the count it would produce).
Output: .ply (binary), .obj or .glb, from the extension; no vertex normals (a UTS is
shaded with each triangle's plane normal).";

/// Flags of `uts subdivide`.
#[derive(clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Input mesh (.obj, .ply, .stl, .gltf, .glb).
    #[arg(required_unless_present = "scene")]
    pub input: Option<PathBuf>,
    /// Output mesh; the format follows the extension (.ply, .obj, .glb).
    #[arg(short, long, required_unless_present = "scene")]
    pub output: Option<PathBuf>,
    /// Scene file (TOML): every object gets its own Lmax (see docs/subdivision.md).
    #[arg(long, value_name = "FILE.toml", conflicts_with_all = ["input", "output", "lmax"])]
    pub scene: Option<PathBuf>,
    /// Longest allowed edge, metres (overrides the view profile).
    #[arg(long, value_name = "LENGTH")]
    pub lmax: Option<f64>,
    /// Subdivision scheme.
    #[arg(long, default_value = "arc", value_parser = parse_scheme)]
    pub scheme: Scheme,
    /// Dihedral angle above which an edge is a crease (computed normals), degrees.
    #[arg(long, value_name = "DEG", default_value_t = 60.0)]
    pub crease_angle: f64,
    /// Normals: auto (the file's where present) or computed (angle-weighted, split at creases).
    #[arg(long, value_enum, default_value = "auto")]
    pub normals: NormalsArg,
    /// Non-manifold edges: straight (subdivide them as shared straight lines) or refuse.
    #[arg(long, value_enum, default_value = "straight")]
    pub non_manifold: NonManifoldArg,
    /// Refuse when the predicted output has more triangles than this.
    #[arg(long, value_name = "N", default_value_t = 200_000_000)]
    pub max_triangles: u64,
    /// Print one JSON object to stdout.
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub view: ViewArgs,
}

/// `--normals`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum NormalsArg {
    /// The file's normals where present.
    Auto,
    /// Always computed.
    Computed,
}

/// `--non-manifold`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum NonManifoldArg {
    /// Subdivide as straight shared edges.
    Straight,
    /// Refuse, naming the edge.
    Refuse,
}

fn parse_scheme(s: &str) -> Result<Scheme, String> {
    s.parse::<Scheme>().map_err(|e| e.to_string())
}

/// Where Lmax came from.
#[derive(Serialize)]
struct LmaxSource {
    /// `flag`, `view` or `scene`.
    from: &'static str,
    dmin_m: Option<f64>,
    alpha_rad: Option<f64>,
}

#[derive(Serialize)]
struct Output<'a> {
    input: String,
    output: String,
    /// `subdivided` or `copied` (already satisfies (1)).
    action: &'static str,
    /// Lmax used, metres (also in the report when subdivided).
    #[serde(skip)]
    lmax_used_m: f64,
    lmax_source: LmaxSource,
    #[serde(flatten)]
    report: Option<&'a SubdivReport>,
    read_s: f64,
    write_s: f64,
}

fn options(args: &Args, lmax_m: f64, scheme: Scheme) -> Result<SubdivOptions, CmdError> {
    if !(args.crease_angle.is_finite() && (0.0..=180.0).contains(&args.crease_angle)) {
        return Err(CmdError::Input(format!(
            "--crease-angle must be between 0 and 180 degrees, got {}",
            args.crease_angle
        )));
    }
    Ok(SubdivOptions::new(lmax_m)
        .with_scheme(scheme)
        .with_crease_angle_rad(args.crease_angle.to_radians())
        .with_max_triangles(args.max_triangles)
        .with_normals(match args.normals {
            NormalsArg::Auto => NormalSource::Auto,
            NormalsArg::Computed => NormalSource::Computed,
        })
        .with_non_manifold(match args.non_manifold {
            NonManifoldArg::Straight => NonManifoldPolicy::Straight,
            NonManifoldArg::Refuse => NonManifoldPolicy::Refuse,
        }))
}

fn read(path: &Path) -> Result<(uts_mesh::Mesh, f64), CmdError> {
    let t = Instant::now();
    let m = uts_io::read_mesh(path).map_err(CmdError::input)?;
    Ok((m, t.elapsed().as_secs_f64()))
}

fn write(path: &Path, mesh: &uts_mesh::Mesh) -> Result<f64, CmdError> {
    let t = Instant::now();
    uts_io::write_mesh(path, mesh).map_err(CmdError::input)?;
    Ok(t.elapsed().as_secs_f64())
}

/// Runs the subdivision with a progress bar on a terminal.
fn subdivide(
    mesh: &uts_mesh::Mesh,
    opts: &SubdivOptions,
    label: &str,
) -> Result<uts_subdiv::Subdivided, CmdError> {
    let bar = if std::io::stderr().is_terminal() && mesh.triangle_count() > 20_000 {
        let b = indicatif::ProgressBar::new(1000);
        b.set_style(
            indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {percent}% {elapsed}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b.set_message(format!("subdividing {label}"));
        Some(b)
    } else {
        None
    };
    let cb = |f: f64| {
        if let Some(b) = &bar {
            b.set_position((f * 1000.0) as u64);
        }
    };
    let r = uts_subdiv::subdivide(mesh, opts, Some(&cb)).map_err(CmdError::input);
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    r
}

fn print_text(o: &Output) {
    match o.report {
        None => println!(
            "{} already satisfies Lmax = {:.6e} m: copied to {}",
            o.input, o.lmax_used_m, o.output
        ),
        Some(r) => {
            println!(
                "{} -> {}: {} -> {} triangles (scheme {}, Lmax {:.6e} m)",
                o.input, o.output, r.input_triangles, r.output_triangles, r.scheme, r.lmax_m
            );
            println!(
                "longest edge {:.6e} m = {:.4} Lmax; ideal count (19) {:.0}, ratio {:.3}",
                r.output.longest_edge_m,
                r.output.longest_edge_over_lmax,
                r.output.ideal_triangles,
                r.output.ratio_to_ideal
            );
            println!(
                "boundary edges {} -> {}, non-manifold {} -> {}, folds {}, creases {}, cracked edges {}",
                r.input_edges.boundary_edges,
                r.output.edges.boundary_edges,
                r.input_edges.non_manifold_edges,
                r.output.edges.non_manifold_edges,
                r.folds,
                r.normals.crease_edges,
                r.cracked_edges
            );
            if r.normals.flipped_normals + r.normals.zero_normals > 0 {
                println!(
                    "normals: {} flipped and {} zero file normals replaced by computed ones",
                    r.normals.flipped_normals, r.normals.zero_normals
                );
            }
            println!(
                "seconds: read {:.3} prepare {:.3} plan {:.3} generate {:.3} measure {:.3} write {:.3}",
                o.read_s,
                r.seconds.prepare,
                r.seconds.plan,
                r.seconds.generate,
                r.seconds.measure,
                o.write_s
            );
        }
    }
}

/// Runs `uts subdivide`.
pub fn run(args: Args) -> CmdResult {
    if let Some(scene) = &args.scene {
        return run_scene(&args, scene);
    }
    let (Some(input), Some(output)) = (&args.input, &args.output) else {
        return Err(CmdError::Input(
            "give INPUT and -o OUTPUT, or --scene".into(),
        ));
    };
    let (mesh, read_s) = read(input)?;
    let (lmax_m, source) = match args.lmax {
        Some(l) => (
            l,
            LmaxSource {
                from: "flag",
                dmin_m: None,
                alpha_rad: None,
            },
        ),
        None => {
            let pts: Vec<[f64; 3]> = mesh
                .positions
                .iter()
                .map(|p| p.as_dvec3().to_array())
                .collect();
            let size =
                uts_view::ObjectSize::from_points(&pts, mesh.area_m2()).ok_or_else(|| {
                    CmdError::Input(format!(
                        "{}: no finite vertex to size the object",
                        input.display()
                    ))
                })?;
            let profile = args.view.resolve_for(input, size.l_ts_m)?;
            let dmin = profile.dmin_or_fit_m(size.l_ts_m);
            (
                uts_view::lmax_m(dmin, profile.alpha_rad),
                LmaxSource {
                    from: "view",
                    dmin_m: Some(dmin),
                    alpha_rad: Some(profile.alpha_rad),
                },
            )
        }
    };
    let opts = options(&args, lmax_m, args.scheme)?;
    let label = input.display().to_string();
    let result = subdivide(&mesh, &opts, &label)?;
    drop(mesh);
    let write_s = write(output, &result.mesh)?;
    let o = Output {
        input: input.display().to_string(),
        output: output.display().to_string(),
        action: "subdivided",
        lmax_used_m: lmax_m,
        lmax_source: source,
        report: Some(&result.report),
        read_s,
        write_s,
    };
    if args.json {
        println!("{}", serde_json::to_string(&o).map_err(CmdError::input)?);
    } else {
        print_text(&o);
    }
    check_condition_1(&result.report)
}

/// The output's contract is condition (1): every edge chord at most Lmax.
/// Should the refinement ever stop short of it, the output is still written
/// (for inspection) but the run fails with exit code 1 instead of passing a
/// mesh that is not a UTS.
fn check_condition_1(r: &uts_subdiv::SubdivReport) -> CmdResult {
    if r.output.longest_edge_over_lmax > 1.0 {
        return Err(CmdError::CheckFailed(format!(
            "the longest output edge is {:.6} Lmax: condition (1) does not hold",
            r.output.longest_edge_over_lmax
        )));
    }
    Ok(ExitCode::SUCCESS)
}

#[derive(Serialize)]
struct SceneOut<'a> {
    scene: String,
    objects: Vec<SceneObjectOut<'a>>,
}

#[derive(Serialize)]
struct SceneObjectOut<'a> {
    name: String,
    dmin_m: f64,
    lmax_m: f64,
    #[serde(flatten)]
    out: Output<'a>,
}

fn run_scene(args: &Args, path: &Path) -> CmdResult {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CmdError::Input(format!("cannot read scene {}: {e}", path.display())))?;
    let scene = Scene::parse(&text, path).map_err(CmdError::input)?;
    let mut reports = Vec::new();
    let mut rows = Vec::new();
    for obj in &scene.objects {
        let base = path.parent().unwrap_or(Path::new("."));
        let (mesh, read_s) = read(&base.join(&obj.mesh))?;
        let plan = scene::plan_object(&scene, path, obj, &mesh).map_err(CmdError::input)?;
        let alpha = scene.alpha_rad(path).map_err(CmdError::input)?;
        if let Some(dir) = plan.output.parent() {
            if !dir.as_os_str().is_empty() {
                std::fs::create_dir_all(dir).map_err(|e| {
                    CmdError::Input(format!("cannot create {}: {e}", dir.display()))
                })?;
            }
        }
        if !scene::needs_subdivision(&mesh, plan.lmax_m) {
            let write_s = write(&plan.output, &mesh)?;
            rows.push((plan, alpha, None, read_s, write_s));
            continue;
        }
        let opts = options(args, plan.lmax_m, plan.scheme)?;
        let r = subdivide(&mesh, &opts, &plan.name)?;
        let write_s = write(&plan.output, &r.mesh)?;
        reports.push(r.report);
        rows.push((plan, alpha, Some(reports.len() - 1), read_s, write_s));
    }
    let objects: Vec<SceneObjectOut> = rows
        .into_iter()
        .map(|(plan, alpha, ri, read_s, write_s)| SceneObjectOut {
            name: plan.name.clone(),
            dmin_m: plan.dmin_m,
            lmax_m: plan.lmax_m,
            out: Output {
                input: plan.mesh.display().to_string(),
                output: plan.output.display().to_string(),
                action: if ri.is_some() { "subdivided" } else { "copied" },
                lmax_used_m: plan.lmax_m,
                lmax_source: LmaxSource {
                    from: "scene",
                    dmin_m: Some(plan.dmin_m),
                    alpha_rad: Some(alpha),
                },
                report: ri.map(|i| &reports[i]),
                read_s,
                write_s,
            },
        })
        .collect();
    if args.json {
        let o = SceneOut {
            scene: path.display().to_string(),
            objects,
        };
        println!("{}", serde_json::to_string(&o).map_err(CmdError::input)?);
    } else {
        for o in &objects {
            println!(
                "object {}: Dmin {:.4} m, Lmax {:.6e} m, {}",
                o.name, o.dmin_m, o.lmax_m, o.out.action
            );
            print_text(&o.out);
        }
    }
    for r in &reports {
        check_condition_1(r)?;
    }
    Ok(ExitCode::SUCCESS)
}
