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
use std::process::ExitCode;

use serde::Serialize;
use uts_cost::{k_op, sweep, ArticleScene, KopPoint, Levels, Scene};

use crate::error::{CmdError, CmdResult};

const EXAMPLES: &str = "\
Examples:
  uts cost                                  K_op (22) for S = 0..4 on Fig. 2's ideal case, cruiser, office
  uts cost --scene office --supersample 16  one scene at 16 samples per pixel (S = 2)
  uts cost --triangles 1.1e6 --rays 786432 --tri-per-ray 1 --saarcor-tri-per-ray 3
                                            a scene given by numbers (the rest from --scene, default ideal)
  uts cost --trav-per-tri 1                 the other reading of (21b): one traversal step per tested triangle
  uts cost --json                           everything as one JSON object

The model (docs/cost.md gives the reconstruction of the garbled print):
  (21a) N_prop = T (3 N_vert + (V - 3) N'_vert + K N_test) + 4^S R T_R N_t
  (21b) N_SaarCOR = 4^S R T_R' (n_trav N_trav + N_trans + N_inter)
  (22)  K_op = N_prop / N_SaarCOR       with V = (2^S + 2)(2^S + 1) / 2, K = 4^S";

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

    /// Print everything as one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs `uts cost`.
pub fn run(args: Args) -> CmdResult {
    run_model(&args)
}

#[derive(Serialize)]
struct SceneReport {
    scene: Scene,
    points: Vec<KopPoint>,
    /// Is the proposed approach cheaper (K_op < 1) at every point?
    cheaper_everywhere: bool,
    /// Does K_op fall as supersampling rises?
    falls_with_supersampling: bool,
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
        SceneArg::All if custom && (args.triangles.is_some() || args.tri_per_ray.is_some() || args.saarcor_tri_per_ray.is_some()) => {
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
            Some(n) => vec![k_op(&s, Levels::from_samples(n).map_err(CmdError::input)?).map_err(CmdError::input)?],
            None => sweep(&s, Levels::new(args.max_levels).map_err(CmdError::input)?).map_err(CmdError::input)?,
        };
        let cheaper_everywhere = points.iter().all(|p| p.k_op.all < 1.0);
        let falls_with_supersampling = points.windows(2).all(|w| w[1].k_op.all < w[0].k_op.all);
        reports.push(SceneReport {
            scene: s,
            points,
            cheaper_everywhere,
            falls_with_supersampling,
        });
    }
    let report = ModelReport { mode: "model", scenes: reports };
    if args.json {
        println!("{}", serde_json::to_string(&report).map_err(CmdError::input)?);
    } else {
        print!("{}", model_text(&report));
    }
    Ok(ExitCode::SUCCESS)
}

fn model_text(r: &ModelReport) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "Operation counts per frame, (21a) proposed vs (21b) SaarCOR, K_op = (22)");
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
            yes(s.falls_with_supersampling)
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
