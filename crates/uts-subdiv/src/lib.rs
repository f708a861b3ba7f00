//! Normal-based adaptive subdivision to the edge bound Lmax of condition (1)
//! of method.md (§3: "subdivide an existing TS").
//!
//! [`subdivide`] welds the input by position, gives every triangle corner a
//! unit normal ([`normals`]), chooses a split count for every edge from its
//! own curved length ([`adaptive`]), and tessellates each triangle from its
//! three edge counts ([`tessellate`]) so that:
//!
//! - every output edge chord is at most `Lmax`;
//! - the output is conforming: each new edge point depends only on its edge
//!   (endpoints, the normals both sides give it, crease flag) and is
//!   computed once, in the edge's canonical order, so a closed input gives a
//!   closed output and an open one keeps its boundary loops;
//! - the triangle count stays near the ideal count (19) of the output's
//!   area, since interior points form a near-equilateral lattice;
//! - the output bytes do not depend on the thread count (chunks are
//!   tessellated in parallel and appended in order, [`ordered`]).
//!
//! Schemes ([`Scheme`]): [`linear`] (flat baseline), [`pn`] (Vlachos 2001),
//! [`pn_aen`] (McDonald and Kilgard 2010), [`phong`] (Boubekeur and Alexa
//! 2008), [`arc`] (circle- and sphere-reproducing, the default) and
//! [`loop_scheme`] (Loop 1987, uniform, a topology-based baseline).
//! [`report`] measures every result; [`scene`] gives each object of a scene
//! its own Lmax.
#![deny(missing_docs)]

pub mod adaptive;
pub mod arc;
pub(crate) mod band;
pub mod buckets;
pub mod chart;
pub mod linear;
pub mod loop_scheme;
pub mod normals;
pub mod ordered;
pub mod phong;
pub mod pn;
pub mod pn_aen;
pub mod report;
pub mod scene;
pub mod scheme;
pub mod tessellate;

use std::time::Instant;

use uts_mesh::{Mesh, MeshError};
// Lengths in error messages: plain where short, scientific where plain
// would run to dozens of digits (`1e-300`).
use uts_view::profile::readable;

pub use normals::{NormalSource, NormalStats};
pub use report::{Phases, SubdivReport};
pub use scheme::{EdgeData, Scheme, TriCtx, UnknownScheme};

/// What to do with an edge used by more than two triangles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum NonManifoldPolicy {
    /// Subdivide, evaluating such edges as straight lines that all their
    /// triangles share (the output keeps them non-manifold). Default.
    #[default]
    Straight,
    /// Refuse the mesh, naming the first such edge.
    Refuse,
}

/// Options of [`subdivide`].
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct SubdivOptions {
    /// Longest allowed output edge, metres (condition (1)). Required, > 0.
    pub lmax_m: f64,
    /// The scheme. Default [`Scheme::Arc`].
    pub scheme: Scheme,
    /// Dihedral angle above which an edge is a crease for computed normals,
    /// radians. Default 60°.
    pub crease_angle_rad: f64,
    /// Where normals come from. Default [`NormalSource::Auto`].
    pub normals: NormalSource,
    /// Refuse (before allocating the output) when the predicted output
    /// exceeds this many triangles. Default 200 million.
    pub max_triangles: u64,
    /// Non-manifold edges. Default [`NonManifoldPolicy::Straight`].
    pub non_manifold: NonManifoldPolicy,
    /// Chart growth ([`chart`]); `max_tris` 1 tessellates every input
    /// triangle on its own. Default [`chart::ChartLimits::default`].
    pub charts: chart::ChartLimits,
}

impl SubdivOptions {
    /// Defaults for the given Lmax (metres).
    pub fn new(lmax_m: f64) -> SubdivOptions {
        SubdivOptions {
            lmax_m,
            scheme: Scheme::default(),
            crease_angle_rad: 60f64.to_radians(),
            normals: NormalSource::Auto,
            max_triangles: 200_000_000,
            non_manifold: NonManifoldPolicy::Straight,
            charts: chart::ChartLimits::default(),
        }
    }

    /// With another scheme.
    pub fn with_scheme(mut self, scheme: Scheme) -> Self {
        self.scheme = scheme;
        self
    }

    /// With another crease angle (radians).
    pub fn with_crease_angle_rad(mut self, a: f64) -> Self {
        self.crease_angle_rad = a;
        self
    }

    /// With another triangle limit.
    pub fn with_max_triangles(mut self, n: u64) -> Self {
        self.max_triangles = n;
        self
    }

    /// With another normal source.
    pub fn with_normals(mut self, n: NormalSource) -> Self {
        self.normals = n;
        self
    }

    /// With other chart limits (`max_tris` 1: no charts).
    pub fn with_chart_limits(mut self, c: chart::ChartLimits) -> Self {
        self.charts = c;
        self
    }

    /// With another non-manifold policy.
    pub fn with_non_manifold(mut self, p: NonManifoldPolicy) -> Self {
        self.non_manifold = p;
        self
    }
}

/// Why [`subdivide`] refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SubdivError {
    /// The input mesh is structurally invalid.
    #[error("invalid input mesh: {0}")]
    InvalidMesh(#[from] MeshError),
    /// Lmax is not a positive finite length.
    #[error("Lmax must be a positive, finite length in metres, got {}", readable(*lmax_m))]
    BadLmax {
        /// The value given.
        lmax_m: f64,
    },
    /// Lmax is too close to the spacing of `f32` positions at the mesh's
    /// coordinates for the output to meet it after rounding.
    #[error(
        "Lmax = {} m is too small for f32 positions at coordinates up to {} m (their \
         spacing there is {:.3e} m): Lmax must be at least {:.4e} m; use a larger Lmax, or \
         move the mesh nearer the origin",
        readable(*lmax_m), readable(*max_abs_coord_m), spacing_m, min_lmax_m
    )]
    LmaxBelowPrecision {
        /// The value given, metres.
        lmax_m: f64,
        /// The largest absolute coordinate of the mesh, metres.
        max_abs_coord_m: f64,
        /// The `f32` spacing there, metres.
        spacing_m: f64,
        /// The smallest Lmax accepted for this mesh, metres.
        min_lmax_m: f64,
    },
    /// The output would exceed the triangle limit.
    #[error(
        "subdividing to Lmax = {} m would produce {} {predicted} triangles, over the \
         limit of {limit}; raise --max-triangles or use a larger Lmax (a farther view)",
        readable(*lmax_m), if *exact { "exactly" } else { "at least" }
    )]
    TooManyTriangles {
        /// Predicted output triangles (exact, or a lower bound).
        predicted: u64,
        /// True when `predicted` is the exact count, false for the area
        /// lower bound (checked first, in time linear in the input).
        exact: bool,
        /// The limit.
        limit: u64,
        /// Lmax, metres.
        lmax_m: f64,
    },
    /// A non-manifold edge under [`NonManifoldPolicy::Refuse`].
    #[error(
        "edge between welded vertices {a} {pa:?} and {b} {pb:?} is used by {faces} triangles \
         (non-manifold); repair the mesh or use the `straight` non-manifold policy"
    )]
    NonManifold {
        /// Lower vertex index (welded numbering).
        a: u32,
        /// Higher vertex index.
        b: u32,
        /// Its position, metres.
        pa: [f32; 3],
        /// Its position, metres.
        pb: [f32; 3],
        /// How many triangles use it.
        faces: u32,
    },
    /// Every input triangle has a repeated corner (after welding by exact
    /// position), so nothing is left to subdivide.
    #[error(
        "all {triangles} input triangle(s) are degenerate (two or three corners at the same \
         position): nothing is left to subdivide"
    )]
    AllDegenerate {
        /// Input triangles.
        triangles: u64,
    },
    /// A broken internal invariant (a bug, not bad input).
    #[error("internal error: {0}")]
    Internal(String),
    /// More vertices than 32-bit indices can hold.
    #[error("the output would need {count} vertices, more than 32-bit indices allow")]
    TooManyVertices {
        /// Vertices needed.
        count: u64,
    },
}

/// A subdivided mesh and its measures.
#[derive(Clone, Debug)]
pub struct Subdivided {
    /// The output: welded positions, triangles, no normals (a UTS is shaded
    /// with each triangle's plane normal, method.md §1).
    pub mesh: Mesh,
    /// What was done and measured.
    pub report: SubdivReport,
}

/// Progress callback: the fraction of input triangles done, 0..=1.
pub type Progress<'a> = &'a (dyn Fn(f64) + Sync);

/// Subdivides `input` until every edge is at most `opts.lmax_m`.
///
/// # Errors
/// See [`SubdivError`]; the triangle limit is checked on an area lower
/// bound first, then on the exact running count while tessellating (past
/// the limit nothing more is kept), before the output mesh is built.
pub fn subdivide(
    input: &Mesh,
    opts: &SubdivOptions,
    progress: Option<Progress>,
) -> Result<Subdivided, SubdivError> {
    if !(opts.lmax_m.is_finite() && opts.lmax_m > 0.0) {
        return Err(SubdivError::BadLmax {
            lmax_m: opts.lmax_m,
        });
    }
    input.validate()?;
    let t0 = Instant::now();
    let prep = normals::prepare(input, opts.normals, opts.crease_angle_rad);
    if prep.mesh.triangles.is_empty() {
        return Err(SubdivError::AllDegenerate {
            triangles: input.triangle_count() as u64,
        });
    }
    if opts.non_manifold == NonManifoldPolicy::Refuse {
        if let Some(e) = prep.edges.edges.iter().find(|e| e.face_count > 2) {
            let [a, b] = e.v;
            return Err(SubdivError::NonManifold {
                a,
                b,
                pa: prep.mesh.positions[a as usize].to_array(),
                pb: prep.mesh.positions[b as usize].to_array(),
                faces: e.face_count,
            });
        }
    }
    // The counts `report::edge_counts(&prep.mesh)` gives, from the adjacency
    // already built.
    let input_edges = report::edge_counts_of(&prep.edges);
    let prepare_s = t0.elapsed().as_secs_f64();
    let (mesh, gen) = if opts.scheme == Scheme::Loop {
        loop_scheme::run(&prep, opts.lmax_m, opts.max_triangles)?
    } else {
        adaptive::run(
            &prep,
            opts.scheme,
            opts.lmax_m,
            opts.max_triangles,
            opts.charts,
            progress,
        )?
    };
    let t2 = Instant::now();
    let m = report::measure(&mesh, opts.lmax_m);
    let measure_s = t2.elapsed().as_secs_f64();
    let report = SubdivReport {
        scheme: opts.scheme,
        lmax_m: opts.lmax_m,
        input_triangles: input.triangle_count() as u64,
        input_edges,
        predicted_triangles: gen.predicted_triangles,
        output_triangles: mesh.triangle_count() as u64,
        output_vertices: mesh.vertex_count() as u64,
        output: m,
        folds: gen.folds,
        fixup_points: gen.fixup_points,
        zipped_triangles: gen.zipped_triangles,
        cracked_edges: gen.cracked_edges,
        charts: gen.charts,
        chart_triangles: gen.chart_triangles,
        normals: prep.stats.clone(),
        seconds: Phases {
            prepare: prepare_s,
            plan: gen.plan_s,
            generate: gen.generate_s,
            measure: measure_s,
        },
    };
    Ok(Subdivided { mesh, report })
}

/// Statistics of the generation stage (shared by the adaptive and Loop paths).
#[derive(Clone, Debug, Default)]
pub struct GenStats {
    /// The exact output count, known before the output mesh is built.
    pub predicted_triangles: u64,
    /// Output triangles whose plane normal points against the parent's
    /// interpolated normal at their centroid.
    pub folds: u64,
    /// Refinement midpoints inserted where an edge was over the target.
    pub fixup_points: u64,
    /// Input triangles tessellated by the strip fallback.
    pub zipped_triangles: u64,
    /// Edges given two separate curves (plain PN at split normals).
    pub cracked_edges: u64,
    /// Charts of more than one input triangle.
    pub charts: u64,
    /// Input triangles in those charts.
    pub chart_triangles: u64,
    /// Seconds spent choosing counts and predicting.
    pub plan_s: f64,
    /// Seconds spent generating.
    pub generate_s: f64,
}
