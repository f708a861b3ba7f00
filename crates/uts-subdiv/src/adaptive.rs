//! Adaptive, conforming subdivision to the edge bound Lmax of condition (1).
//!
//! 1. **Per-edge counts** from each edge's own length: edge `e` is cut into
//!    `n_e = ceil(L_e / Lmax)` pieces at uniform curve parameters; where the
//!    scheme's curve makes a piece's chord longer than the target, `n_e`
//!    grows until none is. Counts depend only on the edge, so both of its
//!    triangles agree.
//! 2. **Refusal before the output is built**: an area lower bound on the
//!    output count, linear in the input, is checked first (an absurd Lmax
//!    is refused at once, "at least N"). Each triangle's spacing is the
//!    lattice spacing over the larger of its edges' stretch and its
//!    interior's ([`interior_stretch`]).
//! 3. **Triangles** are tessellated in fixed chunks of [`CHUNK`] input
//!    triangles by every thread, taken in chunk order and appended strictly
//!    in chunk order by whichever thread finishes the chunk the append
//!    waits for ([`crate::ordered`]: no barrier, the others keep working,
//!    a bounded window of finished chunks): the output is the same for any
//!    thread count. The running count is exact; once it
//!    passes the limit the remaining chunks are only counted, not kept, so
//!    the refusal names the exact count ("exactly N") without the memory
//!    ever holding more than the limit. Otherwise the exact total sizes the
//!    output, which is filled once: input vertices, the edge points
//!    (evaluated once per edge in canonical order, from the lower vertex
//!    index, parameter `i / n_e`, and stored once; every triangle that uses
//!    the edge refers to the same vertex and recomputes the same points
//!    with the same function and arguments for its own measurements, which
//!    gives bitwise the same values), then each chunk's points and
//!    triangles, each chunk freed once copied.
//!
//! Charts ([`crate::chart`]) are grown first: groups of smooth neighbouring
//! triangles tessellated as one polygon, whose inner edges get no points
//! and whose inner vertices are not output.
//!
//! Vertex order of the output: the welded input vertices (less those inside
//! charts), then edge points by edge (sorted by endpoints; none on edges
//! inside charts), then interior points by chart (a single triangle is a
//! chart of one), charts in order of their first triangle.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::Instant;

use glam::{DVec3, Vec3};
use rayon::prelude::*;
use uts_mesh::Mesh;

use crate::chart::{self, ChartLimits, Charts, Domain, Ring2};
use crate::normals::{edge_data, Prepared};
use crate::ordered::for_each_ordered;
use crate::scheme::{edge_point, interior_point, EdgeData, Scheme, TriCtx};
use crate::tessellate::{ring_starts, tessellate, Choice, Flat, Tess};
use crate::{GenStats, Progress, SubdivError};

/// Input triangles per chunk (the unit of parallel work and of ordering).
pub const CHUNK: usize = 64;
/// Interior lattice spacing as a fraction of the target edge length.
pub const LATTICE_SPACING: f64 = 0.99;
/// Largest split count of one edge.
pub const MAX_EDGE_COUNT: u32 = 1 << 20;

const FLAG: u32 = 1 << 31;

/// The spacing of `f32` values at coordinates up to `max_abs_coord_m`
/// (metres): the relative unit there, and never less than the smallest
/// subnormal step `2^-149`, the absolute spacing of the tiniest values.
pub fn f32_spacing_m(max_abs_coord_m: f64) -> f64 {
    (max_abs_coord_m * f32::EPSILON as f64).max(f64::from(f32::from_bits(1)))
}

/// The target edge length: Lmax less a margin for rounding the output
/// coordinates to `f32`.
pub fn target_length_m(lmax_m: f64, max_abs_coord_m: f64) -> f64 {
    lmax_m * (1.0 - 1e-6) - 4.0 * f32_spacing_m(max_abs_coord_m)
}

/// Smallest target, in units of [`f32_spacing_m`], that the tessellation
/// is run for: below it neighbouring output points round onto the same
/// `f32` values and refinement cannot reach Lmax (a 1 m grid at a 1e5 m
/// offset failed condition (1) at 0.5 units and passed at 1).
pub const MIN_TARGET_SPACINGS: f64 = 2.0;

/// [`target_length_m`], or [`SubdivError::LmaxBelowPrecision`] when it is
/// less than [`MIN_TARGET_SPACINGS`] `f32` steps at the mesh's coordinates.
///
/// # Errors
/// [`SubdivError::LmaxBelowPrecision`].
pub fn checked_target_m(lmax_m: f64, max_abs_coord_m: f64) -> Result<f64, SubdivError> {
    let spacing = f32_spacing_m(max_abs_coord_m);
    let target = target_length_m(lmax_m, max_abs_coord_m);
    if target.is_nan() || target < MIN_TARGET_SPACINGS * spacing {
        return Err(SubdivError::LmaxBelowPrecision {
            lmax_m,
            max_abs_coord_m,
            spacing_m: spacing,
            min_lmax_m: (4.0 + MIN_TARGET_SPACINGS) * spacing / (1.0 - 1e-6),
        });
    }
    Ok(target)
}

/// [`checked_target_m`] for a mesh of these positions (metres): its
/// largest absolute coordinate sets the `f32` spacing.
///
/// # Errors
/// [`SubdivError::LmaxBelowPrecision`].
pub fn checked_target_for_m(lmax_m: f64, positions: &[DVec3]) -> Result<f64, SubdivError> {
    let max_abs = positions
        .iter()
        .fold(0.0f64, |m, p| m.max(p.abs().max_element()));
    checked_target_m(lmax_m, max_abs)
}

/// Per-edge plan: split count, stretch of the curve. (What the schemes
/// see of the edge, [`EdgeData`], is recomputed where needed by
/// [`edge_data`]: bitwise the same each time, and not held for every edge
/// at once.)
#[derive(Clone, Debug)]
pub struct EdgePlan {
    /// Split count (pieces).
    pub count: u32,
    /// Longest piece chord over the flat piece length (>= 1 on curves).
    pub stretch: f64,
    /// Number of separate curves (2 for plain PN at split normals).
    pub curves: u8,
}

/// Chooses the split count of one edge.
pub fn plan_edge(scheme: Scheme, data: &EdgeData, target_m: f64) -> EdgePlan {
    let chord = data.p[0].distance(data.p[1]);
    let curves = if scheme.cracks_at_split_normals() && data.split() {
        2
    } else {
        1
    };
    let mut n = ((chord / target_m).ceil() as u32).clamp(1, MAX_EDGE_COUNT);
    let mut longest;
    loop {
        longest = 0.0f64;
        for side in 0..curves as usize {
            let mut prev = data.p[0];
            for i in 1..=n {
                let q = if i == n {
                    data.p[1]
                } else {
                    edge_point(scheme, data, side, i as f64 / n as f64)
                };
                longest = longest.max(prev.distance(q));
                prev = q;
            }
        }
        if longest <= target_m || n >= MAX_EDGE_COUNT || !longest.is_finite() {
            break;
        }
        let grow = ((n as f64 * longest / target_m).ceil() as u32).max(n + 1);
        n = grow.min(MAX_EDGE_COUNT);
    }
    let flat_piece = chord / n as f64;
    let stretch = if flat_piece > 0.0 {
        (longest / flat_piece).max(1.0)
    } else {
        1.0
    };
    EdgePlan {
        count: n,
        stretch,
        curves,
    }
}

/// Runs the adaptive subdivision of a prepared mesh.
///
/// # Errors
/// [`SubdivError::TooManyTriangles`] when the exact prediction exceeds
/// `max_triangles`, [`SubdivError::TooManyVertices`] past 31-bit indices.
pub fn run(
    prep: &Prepared,
    scheme: Scheme,
    lmax_m: f64,
    max_triangles: u64,
    chart_limits: ChartLimits,
    progress: Option<Progress>,
) -> Result<(Mesh, GenStats), SubdivError> {
    let t0 = Instant::now();
    let target = checked_target_for_m(lmax_m, &prep.positions)?;
    let tris = &prep.mesh.triangles;
    // A rigorous lower bound first, in O(T): no triangle with every edge at
    // most the target is larger than the equilateral one, so the output
    // has at least `area / ((sqrt 3 / 4) target^2)` triangles. Refusing on
    // it never iterates over a huge lattice.
    let area_m2: f64 = tris
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| prep.positions[i as usize]);
            0.5 * (b - a).cross(c - a).length()
        })
        .sum();
    let lower = (area_m2 / (3f64.sqrt() / 4.0 * target * target)).floor();
    if lower > max_triangles as f64 {
        return Err(SubdivError::TooManyTriangles {
            predicted: lower.min(u64::MAX as f64) as u64,
            exact: false,
            limit: max_triangles,
            lmax_m,
        });
    }
    // The charts (sequential greedy growth, independent of the thread
    // count; it needs no plans) beside the edge plans (parallel, taken by
    // the other threads; the growth's thread helps once it is done).
    let (charts, plans): (Charts, Vec<EdgePlan>) = rayon::join(
        || chart::grow(prep, target, chart_limits),
        || {
            (0..prep.edges.edges.len())
                .into_par_iter()
                .map(|e| plan_edge(scheme, &edge_data(prep, e), target))
                .collect()
        },
    );
    let h_of = |t: usize| -> f64 {
        let s = prep.edges.tri_edges[t]
            .iter()
            .fold(1.0f64, |m, &e| m.max(plans[e as usize].stretch));
        LATTICE_SPACING / s
    };
    // Edge point offsets (none for edges inside a chart).
    let own_points = |e: usize| -> u64 {
        if charts.interior_edge[e] {
            0
        } else {
            (plans[e].count as u64 - 1) * plans[e].curves as u64
        }
    };
    // Input vertices inside a chart (every edge at them inside it) are
    // not output: the chart's lattice replaces them. The rest keep their
    // order.
    let vmap = kept_vertices(prep, &charts);
    let nv0 = vmap.iter().filter(|&&v| v != u32::MAX).count() as u64;
    let mut offsets = Vec::with_capacity(plans.len());
    let mut acc = nv0;
    for e in 0..plans.len() {
        offsets.push(acc);
        acc += own_points(e);
    }
    if acc >= FLAG as u64 {
        return Err(SubdivError::TooManyVertices { count: acc });
    }
    let plan_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let ctx = Ctx {
        prep,
        plans: &plans,
        offsets: &offsets,
        vmap: &vmap,
        edge_pts: &[],
        scheme,
        target,
        nv0,
    };
    // The output, in order: input vertices, edge points (evaluated once
    // per edge, in place), then each chunk's points and triangles, appended
    // chunk by chunk. The exact size is known only at the end; the buffers
    // reserve a generous bound (address space only: pages are touched as
    // they are written), so they are filled without reallocation or a
    // second copy in all but extreme cases.
    let cap_t = (3.0 * lower + 4096.0).min(max_triangles as f64 + 4096.0) as usize;
    let mut edge_pts: Vec<Vec3> = vec![Vec3::ZERO; (acc - nv0) as usize];
    {
        let mut rest: &mut [Vec3] = &mut edge_pts;
        let mut slices: Vec<&mut [Vec3]> = Vec::with_capacity(plans.len());
        for e in 0..plans.len() {
            let (a, b) = std::mem::take(&mut rest).split_at_mut(own_points(e) as usize);
            slices.push(a);
            rest = b;
        }
        slices
            .into_par_iter()
            .zip(plans.par_iter())
            .enumerate()
            .for_each(|(e, (s, p))| {
                if s.is_empty() {
                    return;
                }
                let data = edge_data(prep, e);
                let n = p.count;
                for side in 0..p.curves as usize {
                    for i in 1..n {
                        s[side * (n as usize - 1) + i as usize - 1] =
                            edge_point(scheme, &data, side, i as f64 / n as f64).as_vec3();
                    }
                }
            });
    }
    let mut positions: Vec<Vec3> = Vec::with_capacity(acc as usize + cap_t / 2);
    positions.extend(
        prep.mesh
            .positions
            .iter()
            .zip(&vmap)
            .filter(|(_, &m)| m != u32::MAX)
            .map(|(p, _)| *p),
    );
    positions.extend_from_slice(&edge_pts);
    let ctx = Ctx {
        edge_pts: &edge_pts,
        ..ctx
    };
    let mut triangles: Vec<[u32; 3]> = Vec::with_capacity(cap_t);
    // Tessellate in fixed chunks, in parallel, appended in chunk order.
    // The running count is exact; once it passes the limit the
    // output is dropped and the rest only counted, so the refusal names the
    // exact count and memory never holds more than the limit.
    // Chunks: consecutive charts of at least CHUNK input triangles.
    let mut chunk_start: Vec<usize> = vec![0];
    let mut in_chunk = 0;
    for c in 0..charts.len() {
        in_chunk += charts.chart(c).len();
        if in_chunk >= CHUNK {
            chunk_start.push(c + 1);
            in_chunk = 0;
        }
    }
    if *chunk_start.last().unwrap_or(&0) != charts.len() {
        chunk_start.push(charts.len());
    }
    let n_chunks = chunk_start.len() - 1;
    // Finished chunks that may wait for the append: 8 per thread (the wave
    // size of the waves this hand-off replaced, so the memory bound is
    // theirs; docs/subdivision.md).
    let window = (rayon::current_num_threads() * 8).max(1);
    let mut stats = GenStats {
        cracked_edges: plans.iter().filter(|p| p.curves == 2).count() as u64,
        charts: (0..charts.len())
            .filter(|&c| charts.chart(c).len() > 1)
            .count() as u64,
        chart_triangles: (0..charts.len())
            .map(|c| charts.chart(c).len())
            .filter(|&n| n > 1)
            .sum::<usize>() as u64,
        plan_s,
        ..GenStats::default()
    };
    let (mut total_t, mut total_p) = (0u64, 0u64);
    let mut count_only = false;
    let mut failed: Option<SubdivError> = None;
    // Whether chunks started now keep their output (cleared once the count
    // passes the limit; a chunk started before that keeps it, and the
    // append drops it).
    let keep = AtomicBool::new(true);
    let done = AtomicU64::new(0);
    // Chunks are tessellated by every thread, taken in order, and appended
    // strictly in chunk order by whichever thread finishes the chunk the
    // append waits for, while the others go on tessellating.
    for_each_ordered(
        n_chunks,
        window,
        Scratch::default,
        |sc, c| {
            let r = chunk_start[c]..chunk_start[c + 1];
            let n = charts.start[r.end] as u64 - charts.start[r.start] as u64;
            let o = ctx.chunk(&charts, r, &h_of, keep.load(Ordering::Relaxed), sc);
            done.fetch_add(n, Ordering::Relaxed);
            o
        },
        |_, o| {
            if o.internal {
                failed = Some(SubdivError::Internal(
                    "a chart failed the flattening it passed while growing".into(),
                ));
                return false;
            }
            total_t += o.n_tris;
            total_p += o.n_points;
            stats.folds += o.folds;
            stats.fixup_points += o.fixups;
            stats.zipped_triangles += o.zipped;
            if acc + total_p >= FLAG as u64 {
                failed = Some(SubdivError::TooManyVertices {
                    count: acc + total_p,
                });
                return false;
            }
            if !count_only {
                let base = positions.len() as u32;
                positions.extend_from_slice(&o.points);
                triangles.extend(
                    o.tris
                        .iter()
                        .map(|t| t.map(|i| if i & FLAG != 0 { (i & !FLAG) + base } else { i })),
                );
                if total_t > max_triangles {
                    // Only counted from here on: memory never holds more
                    // than the limit (and the window).
                    count_only = true;
                    keep.store(false, Ordering::Relaxed);
                    positions = Vec::new();
                    triangles = Vec::new();
                }
            }
            if let Some(p) = progress {
                p(done.load(Ordering::Relaxed) as f64 / tris.len().max(1) as f64);
            }
            true
        },
    );
    if let Some(e) = failed {
        return Err(e);
    }
    stats.predicted_triangles = total_t;
    if count_only {
        return Err(SubdivError::TooManyTriangles {
            predicted: total_t,
            exact: true,
            limit: max_triangles,
            lmax_m,
        });
    }
    stats.generate_s = t1.elapsed().as_secs_f64();
    Ok((Mesh::new(positions, triangles), stats))
}

/// The output index of every input vertex, `u32::MAX` for those whose
/// edges all lie inside charts (vertices on no edge are kept).
fn kept_vertices(prep: &Prepared, charts: &Charts) -> Vec<u32> {
    let nv = prep.positions.len();
    let mut on_edge = vec![false; nv];
    let mut on_border = vec![false; nv];
    for (e, edge) in prep.edges.edges.iter().enumerate() {
        for v in edge.v {
            on_edge[v as usize] = true;
            on_border[v as usize] |= !charts.interior_edge[e];
        }
    }
    let mut next = 0u32;
    (0..nv)
        .map(|v| {
            if on_edge[v] && !on_border[v] {
                u32::MAX
            } else {
                next += 1;
                next - 1
            }
        })
        .collect()
}

/// One chunk's output: interior points and triangles (interior points
/// flagged with [`FLAG`], numbered within the chunk).
struct ChunkOut {
    /// A chart failed the flattening it passed while growing (a bug).
    internal: bool,
    points: Vec<Vec3>,
    tris: Vec<[u32; 3]>,
    n_tris: u64,
    n_points: u64,
    folds: u64,
    fixups: u64,
    zipped: u64,
}

/// Appends a tessellation's triangles to `out` with output indices: ring
/// vertex `i < nb` is `ring_id[i]`, the others are the chunk's points
/// from `base` on (flagged, offset when the chunk is appended);
/// counts the triangles `folded` says face against their patch normal.
#[inline]
fn push_triangles(
    out: &mut ChunkOut,
    tris: &[[u32; 3]],
    ring_id: &[u32],
    nb: u32,
    base: u32,
    folded: impl Fn([u32; 3]) -> bool,
) {
    let id = |i: u32| -> u32 {
        if i < nb {
            ring_id[i as usize]
        } else {
            FLAG | (base + i - nb)
        }
    };
    out.tris.reserve(tris.len());
    for &t in tris {
        if folded(t) {
            out.folds += 1;
        }
        out.tris.push(t.map(id));
    }
}

/// Per-thread buffers.
#[derive(Default)]
struct Scratch {
    probe: Vec<DVec3>,
    tess: Tess,
    ring_p: Vec<DVec3>,
    ring_id: Vec<u32>,
    ring_b: Vec<[f64; 3]>,
    ring_n: Vec<DVec3>,
}

/// Level of the probe grid of [`interior_stretch`] (at most).
pub const PROBE_LEVEL: u32 = 4;
/// The probe level for the triangles of a chart: the chart's spacing is the
/// largest stretch over all its triangles, so a coarser probe per triangle
/// loses little (measured at diag/1000: igea 1.468 → 1.464, bunny 1.355 →
/// 1.352, spot 1.212 → 1.211, suzanne 1.407 → 1.412) and the probes were a
/// third of the time on igea (generate 10.7-12.2 s → 7.4-7.6 s). Level 1 (no
/// probe, edge stretch only) leaves too much to the refinement (igea 1.566).
pub const CHART_PROBE_LEVEL: u32 = 2;

/// How much the scheme's map stretches the triangle's interior: the largest
/// ratio of mapped 3D chord to flat length over the edges of a barycentric
/// probe grid (level half the largest edge count, at most
/// [`PROBE_LEVEL`]; none below level 2). The edge counts already cover the sides; this catches patches
/// that bulge more inside than along their edges.
pub fn interior_stretch(
    flat: &Flat,
    counts: [u32; 3],
    unit_m: f64,
    eval: &dyn Fn([f64; 3]) -> DVec3,
    probe: &mut Vec<DVec3>,
) -> f64 {
    interior_stretch_to(flat, counts, unit_m, eval, probe, PROBE_LEVEL)
}

/// [`interior_stretch`] with the probe level capped at `max_level`.
pub fn interior_stretch_to(
    flat: &Flat,
    counts: [u32; 3],
    unit_m: f64,
    eval: &dyn Fn([f64; 3]) -> DVec3,
    probe: &mut Vec<DVec3>,
    max_level: u32,
) -> f64 {
    let n = counts
        .iter()
        .copied()
        .max()
        .unwrap_or(1)
        .clamp(1, max_level.max(1));
    if n < 2 {
        return 1.0;
    }
    probe.clear();
    // Nodes (i, j) with i + j <= n, row by row.
    for j in 0..=n {
        for i in 0..=(n - j) {
            let bc = [
                (n - i - j) as f64 / n as f64,
                i as f64 / n as f64,
                j as f64 / n as f64,
            ];
            probe.push(eval(bc));
        }
    }
    let row = |j: u32| -> usize { (0..j).map(|r| (n - r + 1) as usize).sum() };
    let id = |i: u32, j: u32| row(j) + i as usize;
    // Flat lengths of the three edge directions of the grid, metres.
    let q = flat.q;
    let dl = [q[1] - q[0], q[2] - q[0], q[2] - q[1]].map(|d| d.length() * unit_m / n as f64);
    let mut s = 1.0f64;
    for j in 0..n {
        for i in 0..(n - j) {
            let a = probe[id(i, j)];
            let pairs = [(probe[id(i + 1, j)], dl[0]), (probe[id(i, j + 1)], dl[1])];
            for (b, l) in pairs {
                if l > 0.0 {
                    s = s.max(a.distance(b) / l);
                }
            }
            let (b, c) = (probe[id(i + 1, j)], probe[id(i, j + 1)]);
            if dl[2] > 0.0 {
                s = s.max(b.distance(c) / dl[2]);
            }
        }
    }
    if s.is_finite() {
        s
    } else {
        1.0
    }
}

#[derive(Clone, Copy)]
struct Ctx<'a> {
    prep: &'a Prepared,
    plans: &'a [EdgePlan],
    /// Output index of each edge's first point.
    offsets: &'a [u64],
    /// The edge points as stored in the output (index minus the input
    /// vertex count); triangles read their ring from here.
    edge_pts: &'a [Vec3],
    scheme: Scheme,
    target: f64,
    /// Output index of each input vertex (`u32::MAX`: inside a chart).
    vmap: &'a [u32],
    /// Output input-vertex count (the first edge point's output index).
    nv0: u64,
}

impl Ctx<'_> {
    /// Tessellates input triangle `t` into `sc.tess` (ring in `sc.ring_*`;
    /// ring ids only once `offsets` is set).
    fn tessellate(&self, t: usize, h: f64, sc: &mut Scratch) -> Choice {
        let prep = self.prep;
        let tri = prep.mesh.triangles[t];
        let te = prep.edges.tri_edges[t];
        let ed = te.map(|e| edge_data(prep, e as usize));
        let (ctx, counts) = self.tri_ctx(t, &ed);
        let (p, reversed, side) = (ctx.p, ctx.reversed, ctx.side);
        sc.ring_p.clear();
        sc.ring_id.clear();
        sc.ring_b.clear();
        for k in 0..3 {
            let plan = &self.plans[te[k] as usize];
            let cnt = plan.count;
            sc.ring_p.push(p[k]);
            let mut bc = [0.0; 3];
            bc[k] = 1.0;
            sc.ring_b.push(bc);
            sc.ring_id.push(self.vmap[tri[k] as usize]);
            for i in 1..cnt {
                let ic = if reversed[k] { cnt - i } else { i };
                // The stored (f32) edge point: both triangles of the edge
                // measure exactly what the output holds.
                let id = self.offsets[te[k] as usize]
                    + (side[k] as u64) * (cnt as u64 - 1)
                    + (ic as u64 - 1);
                sc.ring_id.push(id as u32);
                sc.ring_p
                    .push(self.edge_pts[(id - self.nv0) as usize].as_dvec3());
                let s = i as f64 / cnt as f64;
                let mut bc = [0.0; 3];
                bc[k] = 1.0 - s;
                bc[(k + 1) % 3] = s;
                sc.ring_b.push(bc);
            }
        }
        debug_assert_eq!(ring_starts(counts)[2] + counts[2], sc.ring_p.len() as u32);
        let flat = Flat::new(&p, self.target);
        let scheme = self.scheme;
        let eval = |b: [f64; 3]| interior_point(scheme, &ctx, b);
        let h = h / interior_stretch(&flat, counts, self.target, &eval, &mut sc.probe);
        tessellate(
            &flat,
            counts,
            h,
            &sc.ring_p,
            &eval,
            self.target,
            &mut sc.tess,
        )
    }

    /// The scheme's view of input triangle `t` and its three edge counts.
    fn tri_ctx<'b>(&self, t: usize, ed: &'b [EdgeData; 3]) -> (TriCtx<'b>, [u32; 3]) {
        let prep = self.prep;
        let tri = prep.mesh.triangles[t];
        let te = prep.edges.tri_edges[t];
        let mut reversed = [false; 3];
        let mut side = [0usize; 3];
        let mut counts = [0u32; 3];
        for k in 0..3 {
            let e = &prep.edges.edges[te[k] as usize];
            reversed[k] = tri[k] != e.v[0];
            let plan = &self.plans[te[k] as usize];
            side[k] = if plan.curves == 2 && e.faces[0] as usize != t {
                1
            } else {
                0
            };
            counts[k] = plan.count;
        }
        let (p, n) = (
            tri.map(|i| prep.positions[i as usize]),
            prep.corner_normals[t],
        );
        let ctx = TriCtx {
            p,
            n,
            edges: [&ed[0], &ed[1], &ed[2]],
            reversed,
            side,
            arcs: (self.scheme == Scheme::Arc).then(|| crate::arc::side_arcs(&p, &n)),
        };
        (ctx, counts)
    }

    /// Tessellates chart `c` (of several triangles) and appends it to `out`.
    fn chart(&self, charts: &Charts, c: usize, keep: bool, sc: &mut Scratch, out: &mut ChunkOut) {
        let prep = self.prep;
        let ch = charts.chart(c);
        let fresh;
        let dom = match charts.domains.get(c).and_then(|d| d.as_ref()) {
            Some(d) => d,
            None => {
                let Some(d) = Domain::new(prep, ch, &charts.owner, c as u32, self.target) else {
                    out.internal = true;
                    return;
                };
                fresh = d;
                &fresh
            }
        };
        let eds: Vec<[EdgeData; 3]> = ch
            .iter()
            .map(|&t| prep.edges.tri_edges[t as usize].map(|e| edge_data(prep, e as usize)))
            .collect();
        let ctxs: Vec<(TriCtx<'_>, [u32; 3])> = ch
            .iter()
            .zip(&eds)
            .map(|(&t, ed)| self.tri_ctx(t as usize, ed))
            .collect();
        // The ring: each border side's corner, then its stored edge points.
        sc.ring_p.clear();
        sc.ring_id.clear();
        sc.ring_n.clear();
        let mut counts = Vec::with_capacity(dom.sides.len());
        for s in &dom.sides {
            let (tc, cn) = &ctxs[s.lt as usize];
            let t = ch[s.lt as usize] as usize;
            let k = s.k as usize;
            let e = prep.edges.tri_edges[t][k] as usize;
            let cnt = cn[k];
            counts.push(cnt);
            sc.ring_p.push(tc.p[k]);
            sc.ring_id
                .push(self.vmap[prep.mesh.triangles[t][k] as usize]);
            sc.ring_n.push(tc.n[k]);
            for i in 1..cnt {
                let ic = if tc.reversed[k] { cnt - i } else { i };
                let id = self.offsets[e] + (tc.side[k] as u64) * (cnt as u64 - 1) + (ic as u64 - 1);
                sc.ring_id.push(id as u32);
                sc.ring_p
                    .push(self.edge_pts[(id - self.nv0) as usize].as_dvec3());
                let s = i as f64 / cnt as f64;
                sc.ring_n.push(tc.n[k] * (1.0 - s) + tc.n[(k + 1) % 3] * s);
            }
        }
        let ring = Ring2::new(dom, &counts);
        let scheme = self.scheme;
        // Lattice spacing: the largest stretch of any triangle's edges or
        // interior, measured against its projected shape: the tilt of a
        // triangle to the chart's plane shrinks the spacing too. Measured,
        // this costs fewer points than leaving the stretched lattice edges
        // to the refinement, and the largest stretch fewer than the
        // area-weighted mean (docs/subdivision.md).
        let mut stretch = 1.0f64;
        for (lt, (tc, cn)) in ctxs.iter().enumerate() {
            let t = ch[lt] as usize;
            let mut st = 1.0f64;
            for e in prep.edges.tri_edges[t] {
                st = st.max(self.plans[e as usize].stretch);
            }
            let flat = Flat { q: dom.q[lt] };
            let eval = |b: [f64; 3]| interior_point(scheme, tc, b);
            st = st.max(interior_stretch_to(
                &flat,
                *cn,
                self.target,
                &eval,
                &mut sc.probe,
                CHART_PROBE_LEVEL,
            ));
            stretch = stretch.max(st);
        }
        let h = LATTICE_SPACING / stretch;
        let last = std::cell::Cell::new(usize::MAX);
        let map = |p: glam::DVec2| -> (DVec3, DVec3) {
            let (lt, b, _) = dom.locate_near(p, &last);
            let (tc, _) = &ctxs[lt];
            let x = interior_point(scheme, tc, b);
            let n = tc.n[0] * b[0] + tc.n[1] * b[1] + tc.n[2] * b[2];
            (x, n)
        };
        if !chart::tessellate_chart(dom, &ring, &sc.ring_p, h, &map, self.target, &mut sc.tess) {
            chart::fan(sc.ring_p.len(), &mut sc.tess);
        }
        let tess = &sc.tess;
        out.fixups += tess.fixups as u64;
        if tess.zipped {
            out.zipped += ch.len() as u64;
        }
        out.n_tris += tess.triangles.len() as u64;
        out.n_points += tess.interior_p.len() as u64;
        if !keep {
            return;
        }
        let nb = sc.ring_p.len() as u32;
        let base = out.points.len() as u32;
        out.points
            .extend(tess.interior_p.iter().map(|q| q.as_vec3()));
        let (ring_p, ring_n, ring_id) = (&sc.ring_p, &sc.ring_n, &sc.ring_id);
        // Plain scalar accessors (an array map of (point, normal) pairs
        // compiled to overlapping stack copies).
        let pos = |i: u32| -> DVec3 {
            if i < nb {
                ring_p[i as usize]
            } else {
                tess.interior_p[(i - nb) as usize]
            }
        };
        let nrm = |i: u32| -> DVec3 {
            if i < nb {
                ring_n[i as usize]
            } else {
                tess.interior_n
                    .get((i - nb) as usize)
                    .copied()
                    .unwrap_or(DVec3::ZERO)
            }
        };
        push_triangles(out, &tess.triangles, ring_id, nb, base, |[i, j, k]| {
            let a = pos(i);
            let gn = (pos(j) - a).cross(pos(k) - a);
            gn.dot(nrm(i) + nrm(j) + nrm(k)) < 0.0
        });
    }

    fn chunk(
        &self,
        charts: &Charts,
        range: std::ops::Range<usize>,
        h_of: &(dyn Fn(usize) -> f64 + Sync),
        keep: bool,
        sc: &mut Scratch,
    ) -> ChunkOut {
        let mut out = ChunkOut {
            internal: false,
            points: Vec::new(),
            tris: Vec::new(),
            n_tris: 0,
            n_points: 0,
            folds: 0,
            fixups: 0,
            zipped: 0,
        };
        for c in range {
            let ch = charts.chart(c);
            if ch.len() > 1 {
                self.chart(charts, c, keep, sc, &mut out);
                continue;
            }
            let t = ch[0] as usize;
            self.tessellate(t, h_of(t), sc);
            let tess = &sc.tess;
            out.fixups += tess.fixups as u64;
            out.zipped += tess.zipped as u64;
            out.n_tris += tess.triangles.len() as u64;
            out.n_points += tess.interior_p.len() as u64;
            if !keep {
                continue;
            }
            let n = self.prep.corner_normals[t];
            let nb = sc.ring_p.len() as u32;
            let base = out.points.len() as u32;
            out.points
                .extend(tess.interior_p.iter().map(|q| q.as_vec3()));
            let (ring_p, ring_b, ring_id) = (&sc.ring_p, &sc.ring_b, &sc.ring_id);
            let pos = |i: u32| -> DVec3 {
                if i < nb {
                    ring_p[i as usize]
                } else {
                    tess.interior_p[(i - nb) as usize]
                }
            };
            let bar = |i: u32| -> [f64; 3] {
                if i < nb {
                    ring_b[i as usize]
                } else {
                    tess.interior[(i - nb) as usize]
                }
            };
            push_triangles(&mut out, &tess.triangles, ring_id, nb, base, |[i, j, k]| {
                let a = pos(i);
                let gn = (pos(j) - a).cross(pos(k) - a);
                let (bi, bj, bk) = (bar(i), bar(j), bar(k));
                let w0 = (bi[0] + bj[0] + bk[0]) / 3.0;
                let w1 = (bi[1] + bj[1] + bk[1]) / 3.0;
                let w2 = (bi[2] + bj[2] + bk[2]) / 3.0;
                let pn = n[0] * w0 + n[1] * w1 + n[2] * w2;
                gn.dot(pn) < 0.0
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::normals::{prepare, NormalSource};
    use uts_mesh::procedural;

    #[test]
    fn straight_edge_count_is_the_ceiling() {
        let p = prepare(&procedural::grid(1, 1, 1.0), NormalSource::Auto, 1.0);
        let d = edge_data(&p, 0);
        let plan = plan_edge(Scheme::Linear, &d, 0.3);
        assert_eq!(plan.count, 4);
        assert_eq!(plan.stretch, 1.0);
    }
}

#[cfg(test)]
mod bound_tests {
    use crate::{subdivide, Scheme, SubdivOptions};
    use uts_mesh::procedural;

    #[test]
    fn every_edge_is_within_lmax_on_procedural_meshes() {
        for scheme in [
            Scheme::Linear,
            Scheme::Arc,
            Scheme::Pn,
            Scheme::PnAen,
            Scheme::Phong,
        ] {
            for (name, m, l) in [
                ("ico", procedural::icosahedron(), 0.11),
                ("torus", procedural::torus(1.0, 0.3, 12, 6), 0.05),
                ("uv", procedural::uv_sphere(1.0, 12, 6), 0.08),
                ("cube", procedural::cube_split_normals(), 0.13),
            ] {
                let r = subdivide(&m, &SubdivOptions::new(l).with_scheme(scheme), None).unwrap();
                assert!(
                    r.report.output.longest_edge_m <= l,
                    "{scheme} {name}: {} > {l} ({} fixups, {} tris)",
                    r.report.output.longest_edge_m,
                    r.report.fixup_points,
                    r.report.output_triangles
                );
            }
        }
    }
}

#[cfg(test)]
mod hand_off_tests {
    use crate::{subdivide, Scheme, SubdivError, SubdivOptions};
    use std::sync::Mutex;
    use uts_mesh::procedural;

    fn pool(threads: usize) -> rayon::ThreadPool {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    }

    /// Many chunks (a torus of 2,400 triangles: about 37 chunks), so the
    /// limit is passed in the middle of the hand-off.
    fn torus() -> uts_mesh::Mesh {
        procedural::torus(1.0, 0.3, 60, 20)
    }

    #[test]
    fn a_refusal_names_the_exact_count_for_any_thread_count_and_limit() {
        let m = torus();
        let opts = SubdivOptions::new(0.01).with_scheme(Scheme::Arc);
        let exact = subdivide(&m, &opts, None).unwrap().report.output_triangles;
        for threads in [1, 2, 3] {
            pool(threads).install(|| {
                for limit in [exact - 1, exact - exact / 20, exact - exact / 10] {
                    let e =
                        subdivide(&m, &opts.clone().with_max_triangles(limit), None).unwrap_err();
                    match e {
                        SubdivError::TooManyTriangles {
                            predicted,
                            exact: true,
                            limit: l,
                            ..
                        } => {
                            assert_eq!(predicted, exact, "{threads} threads, limit {limit}");
                            assert_eq!(l, limit);
                        }
                        // Below the area bound the refusal comes first.
                        SubdivError::TooManyTriangles { exact: false, .. } => {
                            assert!(limit < exact - exact / 20, "{threads} threads, {limit}")
                        }
                        other => panic!("{other}"),
                    }
                }
                let ok = subdivide(&m, &opts.clone().with_max_triangles(exact), None).unwrap();
                assert_eq!(ok.report.output_triangles, exact);
            });
        }
    }

    #[test]
    fn progress_rises_to_one_for_any_thread_count() {
        let m = torus();
        for threads in [1, 2, 3] {
            let seen = Mutex::new(Vec::new());
            let cb = |f: f64| seen.lock().unwrap().push(f);
            pool(threads).install(|| {
                subdivide(&m, &SubdivOptions::new(0.01), Some(&cb)).unwrap();
            });
            let seen = seen.into_inner().unwrap();
            assert!(seen.len() > 10, "{threads} threads: {} calls", seen.len());
            assert!(seen.windows(2).all(|w| w[0] <= w[1]), "{threads} threads");
            assert_eq!(seen.last().copied(), Some(1.0), "{threads} threads");
        }
    }
}
