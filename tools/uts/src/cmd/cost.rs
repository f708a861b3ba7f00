//! `uts cost`: the article's operation-count model against SaarCOR
//! (Table 3, (21a), (21b), (22), Fig. 2), counted operations of the real
//! renderer beside it, and the special processor of §9 simulated.
//!
//! Modes (one per branch of [`run`]):
//! - no input: `K_op` (22) against supersampling for Fig. 2's scenes, or
//!   for a scene given by `--triangles`, `--rays`, ...;
//! - `--measure IN.uts`: the renderer's counted operations per stage beside
//!   (21a) for the same `T`, `R` and supersampling;
//! - `--simulate IN.uts`: the cycle-level pipeline model driven by the file's
//!   triangle stream, and what Table 2's scenes need at 30 frames/s.
//!
//! All numbers come from `uts_cost` (and `uts_render` for the counts); this
//! file parses flags and prints.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde::Serialize;
use uts_cost::measure::{measure, MeasureOptions, Measurement};
use uts_cost::pipeline::Hardware;
use uts_cost::realtime::{realtime_row, table2_targets, RealtimeRow, TARGET_FPS};
use uts_cost::simulate::{simulate_frame, FrameSetup, SimulationReport};
use uts_cost::source::{CameraChoice, StreamSummary, UtsStream};
use uts_cost::{k_op, sweep, ArticleScene, KopPoint, Levels, Scene};
use uts_render::{Camera, FaceCulling, RenderOptions, Supersample};

use crate::error::{CmdError, CmdResult};

const EXAMPLES: &str = "\
Examples:
  uts cost                            K_op (22), S = 0..4, Fig. 2's three scenes
  uts cost --scene office --supersample 16
                                      one scene at 16 samples per pixel (S = 2)
  uts cost --triangles 1.1e6 --tri-per-ray 1 --saarcor-tri-per-ray 3
                                      a scene given by numbers (rest: ideal)
  uts cost --trav-per-tri 1           the other reading of (21b)
  uts cost --json                     everything as one JSON object
  uts cost --measure spot.uts         counted ops at 1, 4, 16 samples beside (21a)
  uts cost --measure spot.uts --supersample 4 --width 256 --height 192 --dir 1,0.5,1
  uts cost --simulate spot.uts        the 5-stage processor; Table 2 at 30 fps
  uts cost --simulate spot.uts --lanes 4 --units 2 --bus-bits-per-clock 16

The model (docs/cost.md gives the reconstruction of the garbled print):
  (21a) N_prop = T (3 N_vert + (V - 3) N'_vert + K N_test) + 4^S R T_R N_t
  (21b) N_SaarCOR = 4^S R T_R' (n_trav N_trav + N_trans + N_inter)
  (22)  K_op = N_prop / N_SaarCOR,  V = (2^S + 2)(2^S + 1) / 2,  K = 4^S

Camera (--measure, --simulate): the file's view record gives the screen,
the pixel angle alpha (vertical fov = 2 atan(H alpha / 2)) and Dmin; the
eye is Dmin from the centre of the file's box along --dir (default 0,0,1).
Without a view record: 1024 x 768, fov 0.75 rad, the distance of (15).";

/// Which of Fig. 2's scenes the model reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SceneArg {
    /// All three (default).
    All,
    /// Fig. 2a: one triangle per ray, T = R.
    Ideal,
    /// Fig. 2b: "cruiser".
    Cruiser,
    /// Fig. 2c: "office".
    Office,
}

/// Flags of `uts cost`.
#[derive(clap::Args)]
#[command(after_help = EXAMPLES)]
pub struct Args {
    /// Which article scene to report (default all; `ideal` is the base of a
    /// scene given by numbers when --scene is not named).
    #[arg(long, value_enum, default_value = "all")]
    pub scene: SceneArg,

    /// T: scene (UTS) triangles of the proposed approach; overrides the scene's.
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    pub triangles: Option<f64>,

    /// R: rays without supersampling (pixels); overrides the scene's (786432).
    #[arg(long, value_name = "R", allow_negative_numbers = true)]
    pub rays: Option<f64>,

    /// T_R of the proposed approach: triangles met (hits) per sample ray.
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub tri_per_ray: Option<f64>,

    /// T_R of SaarCOR: triangles tested per ray.
    #[arg(long, value_name = "X", allow_negative_numbers = true)]
    pub saarcor_tri_per_ray: Option<f64>,

    /// SaarCOR kd-tree traversal steps per tested triangle (the 4 of (21b); default 4).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub trav_per_tri: Option<f64>,

    /// Report one supersampling only: samples per pixel, a power of 4 (1, 4, 16, ...).
    #[arg(long, value_name = "N", conflicts_with = "max_levels")]
    pub supersample: Option<u64>,

    /// Sweep S = 0 ..= this many Sierpinski levels (default 4: up to 256 samples per pixel).
    #[arg(long, value_name = "S", default_value_t = 4)]
    pub max_levels: u32,

    /// Count the renderer's operations on this packed file beside (21a).
    #[arg(long, value_name = "IN.uts", conflicts_with_all = ["simulate", "triangles", "rays", "scene", "max_levels"])]
    pub measure: Option<PathBuf>,

    /// Simulate the special processor on this packed file's triangle stream.
    #[arg(long, value_name = "IN.uts", conflicts_with_all = ["triangles", "rays", "scene", "max_levels"])]
    pub simulate: Option<PathBuf>,

    #[command(flatten)]
    pub camera: CameraArgs,

    #[command(flatten)]
    pub hardware: HardwareArgs,

    /// Print everything as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Camera flags of `--measure` and `--simulate` (defaults in the help text).
#[derive(clap::Args)]
pub struct CameraArgs {
    /// Image width, pixels.
    #[arg(long, value_name = "PX")]
    pub width: Option<u32>,
    /// Image height, pixels.
    #[arg(long, value_name = "PX")]
    pub height: Option<u32>,
    /// Vertical field of view, degrees.
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub fov_deg: Option<f64>,
    /// Eye distance from the look-at point, metres.
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub distance_m: Option<f64>,
    /// Direction from the look-at point to the eye (not zero).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_direction, allow_negative_numbers = true)]
    pub dir: Option<[f64; 3]>,
    /// Eye position, metres (overrides --distance-m and --dir).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_negative_numbers = true)]
    pub eye: Option<[f64; 3]>,
    /// Look-at point, metres (default: the centre of the file's box).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_negative_numbers = true)]
    pub look_at: Option<[f64; 3]>,
    /// Up vector.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_negative_numbers = true)]
    pub up: Option<[f64; 3]>,
    /// Draw back faces too (default: cull them, as the renderer does).
    #[arg(long)]
    pub no_cull: bool,
}

/// Hardware flags of `--simulate`.
#[derive(clap::Args)]
pub struct HardwareArgs {
    /// Parallel units (default 1).
    #[arg(long, value_name = "U", default_value_t = 1)]
    pub units: u32,
    /// Child lanes of stages 3-5 per unit (default 16).
    #[arg(long, value_name = "L", default_value_t = 16)]
    pub lanes: u32,
    /// Input bus bits per clock per unit (default: unlimited).
    #[arg(long, value_name = "BITS", allow_negative_numbers = true)]
    pub bus_bits_per_clock: Option<f64>,
    /// Clock of a unit for the "units needed" column, MHz (default 90, SaarCOR's FPGA).
    #[arg(
        long,
        value_name = "MHZ",
        default_value_t = 90.0,
        allow_negative_numbers = true
    )]
    pub clock_mhz: f64,
    /// Skip the Table 2 rows (one simulation per row).
    #[arg(long)]
    pub no_table2: bool,
}

fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>().map_err(|e| format!("{x:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok([x, y, z]),
        _ => Err(format!("expected three finite numbers X,Y,Z, got {s:?}")),
    }
}

/// `--dir`: three finite numbers, not all zero (a zero direction has no
/// eye to place; it was silently replaced by +z).
fn parse_direction(s: &str) -> Result<[f64; 3], String> {
    let v = parse_vec3(s)?;
    if v.iter().all(|&c| c == 0.0) {
        return Err(format!(
            "the direction {s:?} is zero; give a non-zero X,Y,Z"
        ));
    }
    Ok(v)
}

/// Runs `uts cost`.
pub fn run(args: Args) -> CmdResult {
    if let Some(p) = &args.measure {
        return run_measure(&args, p);
    }
    if let Some(p) = &args.simulate {
        return run_simulate(&args, p);
    }
    run_model(&args)
}

fn read_stream(p: &Path) -> Result<UtsStream, CmdError> {
    let f = std::fs::File::open(p).map_err(|e| CmdError::Input(format!("{}: {e}", p.display())))?;
    UtsStream::read(std::io::BufReader::new(f))
        .map_err(|e| CmdError::Input(format!("{}: {e}", p.display())))
}

fn camera_choice(c: &CameraArgs) -> CameraChoice {
    CameraChoice {
        width_px: c.width,
        height_px: c.height,
        fov_y_deg: c.fov_deg,
        distance_m: c.distance_m,
        direction: c.dir,
        eye_m: c.eye,
        look_at_m: c.look_at,
        up: c.up,
    }
}

fn supersamples(n: Option<u64>) -> Result<Vec<Supersample>, CmdError> {
    match n {
        None => Ok(vec![Supersample::X1, Supersample::X4, Supersample::X16]),
        Some(n) => u32::try_from(n)
            .ok()
            .and_then(Supersample::from_count)
            .map(|s| vec![s])
            .ok_or_else(|| {
                CmdError::Input(format!(
                    "--supersample {n}: the renderer takes 1, 4 or 16 samples per pixel"
                ))
            }),
    }
}

/// Most samples a frame may have (a 2 GiB frame buffer of 8-byte words).
const MAX_SAMPLES: u64 = 1 << 28;

fn check_frame_size(camera: &Camera, ss: Supersample) -> Result<(), CmdError> {
    let n = camera.width_px as u64 * camera.height_px as u64 * ss.count() as u64;
    if n > MAX_SAMPLES {
        return Err(CmdError::Input(format!(
            "{} x {} px at {} samples per pixel is {n} samples, more than {MAX_SAMPLES}; use a smaller --width/--height",
            camera.width_px,
            camera.height_px,
            ss.count()
        )));
    }
    Ok(())
}

fn setup(s: &UtsStream, camera: Camera, ss: Supersample, cull: bool) -> FrameSetup {
    FrameSetup {
        camera,
        lattice: s.header.lattice,
        scene: s.scene,
        options: RenderOptions::default()
            .with_supersample(ss)
            .with_culling(if cull {
                FaceCulling::Back
            } else {
                FaceCulling::None
            }),
    }
}

#[derive(Serialize)]
struct MeasureReport {
    mode: &'static str,
    file: String,
    stream: StreamSummary,
    camera: Camera,
    options: MeasureOptions,
    measurements: Vec<Measurement>,
}

fn run_measure(args: &Args, p: &Path) -> CmdResult {
    let s = read_stream(p)?;
    let camera = camera_choice(&args.camera).camera(&s, 1.0);
    let opts = MeasureOptions {
        tri_per_ray: args.tri_per_ray,
        saarcor_tri_per_ray: args.saarcor_tri_per_ray.unwrap_or(1.0),
        traversal_per_triangle: args
            .trav_per_tri
            .unwrap_or(uts_cost::saarcor::DEFAULT_TRAVERSAL_PER_TRIANGLE),
    };
    let blocks = s.stream_blocks();
    let mut measurements = Vec::new();
    for ss in supersamples(args.supersample)? {
        check_frame_size(&camera, ss)?;
        let m = measure(&setup(&s, camera, ss, !args.camera.no_cull), &blocks, &opts)
            .map_err(CmdError::input)?;
        measurements.push(m);
    }
    let all_equal = measurements.iter().all(|m| m.datapath_counters_equal);
    let report = MeasureReport {
        mode: "measure",
        file: p.display().to_string(),
        stream: s.summary(),
        camera,
        options: opts,
        measurements,
    };
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(CmdError::input)?
        );
    } else {
        print!("{}", measure_text(&report));
    }
    if !all_equal {
        return Err(CmdError::CheckFailed(
            "the simulator's datapath counted differently from the renderer".into(),
        ));
    }
    Ok(ExitCode::SUCCESS)
}

fn measure_text(r: &MeasureReport) -> String {
    let mut o = String::new();
    let c = &r.camera;
    let _ = writeln!(
        o,
        "{}: {} triangles in {} blocks, {:.3} bits/triangle; camera {} x {} px, fov {:.3} deg, eye {:?}",
        r.file, r.stream.triangles, r.stream.blocks, r.stream.bits_per_triangle, c.width_px, c.height_px, c.fov_y_deg, c.eye_m
    );
    for m in &r.measurements {
        let _ = writeln!(
            o,
            "\nS = {} ({} samples/pixel): T = {}, R = {}, hits per sample ray {:.4} (model uses {:.4})",
            m.levels, m.samples_per_pixel, m.triangles, m.rays, m.tri_per_ray_measured, m.tri_per_ray_model
        );
        let _ = writeln!(
            o,
            "  {:<32} {:>12} {:>12} {:>14} {:>14} {:>7}",
            "block", "counted", "(21a)", "counted ops", "(21a) ops", "ratio"
        );
        for b in &m.blocks {
            let _ = writeln!(
                o,
                "  {:<32} {:>12.0} {:>12.0} {:>14.0} {:>14.0} {:>7}",
                b.block,
                b.counted_events,
                b.model_events,
                b.counted_ops.total(),
                b.model_ops.total(),
                b.ratio
                    .map(|r| format!("{r:.4}"))
                    .unwrap_or_else(|| "-".into())
            );
        }
        for b in &m.blocks {
            let _ = writeln!(o, "    {}: {}", b.block, b.why);
        }
        let _ = writeln!(
            o,
            "  total ops: counted {:.6e}, (21a) {:.6e}, ratio {:.4}; renderer midpoints evaluated {} (3 per split)",
            m.counted_total.total(),
            m.model_total.total(),
            m.counted_total.total() / m.model_total.total(),
            m.renderer_midpoints
        );
        let _ = writeln!(
            o,
            "  K_op against (21b) ({} tested triangle(s) per ray): counted {:.4}, (21a) {:.4}; simulator datapath counts equal the renderer's: {}",
            r.options.saarcor_tri_per_ray,
            m.k_op_counted.all,
            m.k_op_model.all,
            yes(m.datapath_counters_equal)
        );
    }
    o
}

#[derive(Serialize)]
struct SimulateReport {
    mode: &'static str,
    file: String,
    stream: StreamSummary,
    camera: Camera,
    frame: SimulationReport,
    clock_mhz: f64,
    fps: f64,
    table2: Vec<RealtimeRow>,
}

fn run_simulate(args: &Args, p: &Path) -> CmdResult {
    let s = read_stream(p)?;
    let choice = camera_choice(&args.camera);
    let camera = choice.camera(&s, 1.0);
    let h = &args.hardware;
    let hw = Hardware {
        units: h.units,
        lanes: h.lanes,
        bus_bits_per_clock: h.bus_bits_per_clock,
        ..Hardware::default()
    };
    hw.validate().map_err(CmdError::input)?;
    let clock_hz = h.clock_mhz * 1e6;
    if !(clock_hz >= 1.0 && clock_hz.is_finite()) {
        return Err(CmdError::Input(format!(
            "--clock-mhz {} must be a positive finite clock",
            h.clock_mhz
        )));
    }
    let ss = supersamples(Some(args.supersample.unwrap_or(1)))?[0];
    check_frame_size(&camera, ss)?;
    check_frame_size(&camera, Supersample::X16)?;
    let blocks = s.stream_blocks();
    let cull = !args.camera.no_cull;
    let (frame, _) = simulate_frame(&setup(&s, camera, ss, cull), &blocks, &hw, true)
        .map_err(CmdError::input)?;
    let mut table2 = Vec::new();
    if !h.no_table2 {
        for t in table2_targets() {
            let ss_t = Supersample::from_count(t.n_sub)
                .ok_or_else(|| CmdError::Input(format!("Table 2 row N_sub = {}", t.n_sub)))?;
            let cam_t = choice.camera(&s, t.distance_scale());
            let (r, _) = simulate_frame(&setup(&s, cam_t, ss_t, cull), &blocks, &hw, false)
                .map_err(CmdError::input)?;
            table2.push(
                realtime_row(&t, &r, hw.units, clock_hz, TARGET_FPS).map_err(CmdError::input)?,
            );
        }
    }
    let equal = frame
        .agreement
        .map(|a| a.frames_equal && a.counters_equal)
        .unwrap_or(false);
    let report = SimulateReport {
        mode: "simulate",
        file: p.display().to_string(),
        stream: s.summary(),
        camera,
        frame,
        clock_mhz: h.clock_mhz,
        fps: TARGET_FPS,
        table2,
    };
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(CmdError::input)?
        );
    } else {
        print!("{}", simulate_text(&report));
    }
    if !equal {
        return Err(CmdError::CheckFailed(
            "the simulated frame differs from the software renderer's paper frame".into(),
        ));
    }
    Ok(ExitCode::SUCCESS)
}

fn simulate_text(r: &SimulateReport) -> String {
    let mut o = String::new();
    let f = &r.frame;
    let (p, w, hw) = (&f.pipeline, &f.work, &f.hardware);
    let _ = writeln!(
        o,
        "{}: {} triangles, {:.3} bits/triangle; {} unit(s) x {} child lanes, bus {}; {} samples/pixel, {} x {} px",
        r.file,
        r.stream.triangles,
        r.stream.bits_per_triangle,
        hw.units,
        hw.lanes,
        hw.bus_bits_per_clock.map(|b| format!("{b} bits/clock/unit")).unwrap_or_else(|| "unlimited".into()),
        f.samples_per_pixel,
        r.camera.width_px,
        r.camera.height_px
    );
    let _ = writeln!(
        o,
        "  stream: {} streamed ({} in culled blocks), {} drawn, {} splits, {} child vertices, {} children tested, {} hits, deepest level {}",
        p.triangles, w.triangles_in_culled_blocks, w.drawn, w.splits, w.child_vertices, w.leaves, w.hits, w.max_levels
    );
    let _ = writeln!(
        o,
        "  triangles by children tested: 0: {}, 1: {}, 2-4: {}, 5-16: {}, 17-64: {}, more: {}",
        w.leaves_histogram[0],
        w.leaves_histogram[1],
        w.leaves_histogram[2],
        w.leaves_histogram[3],
        w.leaves_histogram[4],
        w.leaves_histogram[5]
    );
    let _ = writeln!(
        o,
        "  pipeline: {} clocks, {:.4} triangles/clock ({:.4} clocks/triangle/unit), subdivision stalls {}, bus stalls {}, fill+drain {}, lane use {:.3}",
        p.clocks, p.triangles_per_clock, p.clocks_per_triangle_per_unit, p.subdivision_stall_clocks, p.bus_stall_clocks, p.fill_drain_clocks, p.lane_utilisation
    );
    if let Some(a) = f.agreement {
        let _ = writeln!(
            o,
            "  image vs software renderer (paper): {} of {} samples equal ({} covered); frames equal: {}; counters equal: {}",
            a.samples_equal,
            a.samples,
            a.covered,
            yes(a.frames_equal),
            yes(a.counters_equal)
        );
    }
    if !r.table2.is_empty() {
        let _ = writeln!(
            o,
            "\nTable 2 at {} fps (clocks per triangle measured on this stream at D/Dmin and N_sub; {} unit(s); units at {} MHz):",
            r.fps, hw.units, r.clock_mhz
        );
        let _ = writeln!(
            o,
            "  {:<9} {:>5} {:>5} {:>8} {:>9} {:>9} {:>9} {:>8} {:>10} {:>6} {:>10} {:>10} {:>10}",
            "object",
            "D m",
            "N_sub",
            "N_t",
            "N_t^max",
            "measured",
            "clk/tri",
            "stall",
            "clock MHz",
            "units",
            "bus MB/s",
            "@16 bit",
            "@4 byte"
        );
        for t in &r.table2 {
            let g = &t.target;
            let _ = writeln!(
                o,
                "  {:<9} {:>5} {:>5} {:>8.2e} {:>9.2e} {:>9.2e} {:>9.4} {:>8.4} {:>10.2} {:>6} {:>10.2} {:>10.2} {:>10.2}",
                g.object,
                g.d_m,
                g.n_sub,
                g.n_t,
                g.n_t_max_printed,
                t.n_t_max_measured,
                t.clocks_per_triangle,
                t.subdivision_stall_share,
                t.clock_hz_needed / 1e6,
                t.units_needed,
                t.bus_bytes_per_s / 1e6,
                t.bus_bytes_per_s_16_bit / 1e6,
                t.bus_bytes_per_s_4_byte / 1e6
            );
        }
    }
    o
}

#[derive(Serialize)]
struct SceneReport {
    scene: Scene,
    points: Vec<KopPoint>,
    /// Is the proposed approach cheaper (K_op < 1) at every point?
    cheaper_everywhere: bool,
    /// Does K_op fall as supersampling rises? (`null` for a single point.)
    falls_with_supersampling: Option<bool>,
}

#[derive(Serialize)]
struct ModelReport {
    mode: &'static str,
    scenes: Vec<SceneReport>,
}

fn scenes_of(args: &Args) -> Result<Vec<Scene>, CmdError> {
    let custom = args.triangles.is_some()
        || args.rays.is_some()
        || args.tri_per_ray.is_some()
        || args.saarcor_tri_per_ray.is_some()
        || args.trav_per_tri.is_some();
    let bases: Vec<ArticleScene> = match args.scene {
        SceneArg::All
            if custom
                && (args.triangles.is_some()
                    || args.tri_per_ray.is_some()
                    || args.saarcor_tri_per_ray.is_some()) =>
        {
            vec![ArticleScene::Ideal]
        }
        SceneArg::All => ArticleScene::ALL.to_vec(),
        SceneArg::Ideal => vec![ArticleScene::Ideal],
        SceneArg::Cruiser => vec![ArticleScene::Cruiser],
        SceneArg::Office => vec![ArticleScene::Office],
    };
    bases
        .into_iter()
        .map(|a| {
            let mut s = a.scene();
            if let Some(t) = args.triangles {
                s.triangles = t;
                s.name = "custom";
            }
            if let Some(r) = args.rays {
                s.rays = r;
                if a == ArticleScene::Ideal && args.triangles.is_none() {
                    s.triangles = r; // the ideal case keeps T = R
                }
            }
            if let Some(x) = args.tri_per_ray {
                s.tri_per_ray = x;
                s.name = "custom";
            }
            if let Some(x) = args.saarcor_tri_per_ray {
                s.saarcor_tri_per_ray = x;
                s.name = "custom";
            }
            if let Some(x) = args.trav_per_tri {
                s.traversal_per_triangle = x;
            }
            s.validate().map_err(CmdError::input)?;
            Ok(s)
        })
        .collect()
}

fn run_model(args: &Args) -> CmdResult {
    let scenes = scenes_of(args)?;
    let mut reports = Vec::new();
    for s in scenes {
        let points = match args.supersample {
            Some(n) => vec![k_op(&s, Levels::from_samples(n).map_err(CmdError::input)?)
                .map_err(CmdError::input)?],
            None => sweep(&s, Levels::new(args.max_levels).map_err(CmdError::input)?)
                .map_err(CmdError::input)?,
        };
        let cheaper_everywhere = points.iter().all(|p| p.k_op.all < 1.0);
        let falls_with_supersampling =
            (points.len() >= 2).then(|| points.windows(2).all(|w| w[1].k_op.all < w[0].k_op.all));
        reports.push(SceneReport {
            scene: s,
            points,
            cheaper_everywhere,
            falls_with_supersampling,
        });
    }
    let report = ModelReport {
        mode: "model",
        scenes: reports,
    };
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(CmdError::input)?
        );
    } else {
        print!("{}", model_text(&report));
    }
    Ok(ExitCode::SUCCESS)
}

fn model_text(r: &ModelReport) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "Operation counts per frame, (21a) proposed vs (21b) SaarCOR, K_op = (22)"
    );
    for s in &r.scenes {
        let sc = &s.scene;
        let _ = writeln!(
            o,
            "\nscene {}: T = {:.4e} triangles, R = {} rays, T_R = {} (proposed), {} (SaarCOR), {} traversal steps per tested triangle",
            sc.name, sc.triangles, sc.rays, sc.tri_per_ray, sc.saarcor_tri_per_ray, sc.traversal_per_triangle
        );
        let _ = writeln!(
            o,
            "{:>3} {:>8} {:>14} {:>14} {:>9} {:>9} {:>9}",
            "S", "samples", "N_prop", "N_SaarCOR", "K_op", "K_alu", "K_mul"
        );
        for p in &s.points {
            let _ = writeln!(
                o,
                "{:>3} {:>8} {:>14.6e} {:>14.6e} {:>9.4} {:>9.4} {:>9.4}",
                p.levels,
                p.samples_per_pixel,
                p.proposed_total.total(),
                p.saarcor_total.total(),
                p.k_op.all,
                p.k_op.alu,
                p.k_op.multiplicative
            );
        }
        let _ = writeln!(
            o,
            "  proposed cheaper at every S: {}; K_op falls as S rises: {}",
            yes(s.cheaper_everywhere),
            s.falls_with_supersampling
                .map(yes)
                .unwrap_or("n/a (one point)")
        );
    }
    o
}

fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}
