//! Bit-budget verification of a packed file (method.md §4-§5): what the
//! view profile calls for by (16), (17), (18) and (20), against what the
//! file actually uses, measured by decoding it.
//!
//! The budget a file declares: its `Lmax` must not exceed the bound (1) of
//! its view profile, `Lmax = 2 Dmin tan(alpha/2)`; and its mean bits per
//! triangle must not exceed the article's record `VT = 3 n_offset + 1` with
//! `n_offset = ceil(log2 M)` (18) — three offset components plus one strip
//! control bit, which is 16 bits at M = 25 as the article states. Both are
//! checked in [`BudgetReport::violations`].

use std::io::Read;

use serde::Serialize;

use crate::block::BLOCK_HEADER_BYTES;
use crate::decoder::BlockReader;
use crate::error::FormatError;
use crate::header::{Header, HEADER_BYTES};

/// Bytes per decoded triangle in memory (`3 x [i32; 3]`).
pub const DECODED_TRIANGLE_BYTES: u64 = 36;

/// Per field: the bits the formulas call for and the bits the file uses.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FieldBudget {
    /// Field name.
    pub field: &'static str,
    /// Formula number in method.md.
    pub formula: &'static str,
    /// Bits the formula calls for.
    pub called_for_bits: f64,
    /// Bits the file uses (mean over blocks where per-block).
    pub used_bits: f64,
    /// Largest per-block value, where per-block.
    pub used_max_bits: f64,
}

/// The measured budget of a packed file.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BudgetReport {
    /// The file header.
    pub header: Header,
    /// Lmax of (1) from the view profile, metres (`None` without one).
    pub lmax_condition1_m: Option<f64>,
    /// Per-field budgets.
    pub fields: Vec<FieldBudget>,
    /// The article's record budget `VT = 3 ceil(log2 M) + 1`, bits per
    /// triangle.
    pub record_budget_bits: u32,
    /// Triangles.
    pub triangles: u64,
    /// Blocks.
    pub blocks: u64,
    /// Bytes of the file as stored.
    pub file_bytes: u64,
    /// Bytes of the raw block stream (header, blocks, end record).
    pub raw_bytes: u64,
    /// Stored bits per triangle, everything included.
    pub bits_per_triangle: f64,
    /// Payload bits per triangle (no file or block headers).
    pub payload_bits_per_triangle: f64,
    /// Bytes per triangle as stored.
    pub bytes_per_triangle: f64,
    /// Records that needed escapes.
    pub escapes: u64,
    /// Fraction of following-triangle records that needed escapes.
    pub escape_fraction: f64,
    /// Longest decoded edge, LSB steps (Euclidean).
    pub max_edge_lsb: f64,
    /// Decoded edges longer than `M + sqrt(3)` LSB (longer than Lmax plus
    /// the snapping of both ends).
    pub edges_over_lmax: u64,
    /// Memory of the packed file, bytes (= file bytes).
    pub memory_packed_bytes: u64,
    /// Memory of the decoded triangles, bytes (36 per triangle).
    pub memory_decoded_bytes: u64,
    /// Bandwidth to send the object once per frame (20), bytes per second,
    /// at the profile's frame period (`None` without a view profile).
    pub bandwidth_bytes_per_s: Option<f64>,
    /// Largest memory of one decoded block, bytes (the streaming decoder's
    /// working set).
    pub max_block_decoded_bytes: u64,
}

impl BudgetReport {
    /// What exceeds the declared budget, as sentences (empty: within).
    pub fn violations(&self) -> Vec<String> {
        let mut v = Vec::new();
        if let Some(l) = self.lmax_condition1_m {
            if self.header.lmax_m > l * (1.0 + 1e-9) {
                v.push(format!(
                    "the file's Lmax {} m exceeds the bound (1) of its view profile, {} m",
                    self.header.lmax_m, l
                ));
            }
        }
        if self.bits_per_triangle > self.record_budget_bits as f64 {
            v.push(format!(
                "{:.3} bits per triangle exceed the record budget VT = 3 ceil(log2 M) + 1 = {} bits",
                self.bits_per_triangle, self.record_budget_bits
            ));
        }
        if self.edges_over_lmax > 0 {
            v.push(format!(
                "{} decoded edges are longer than Lmax (M + sqrt 3 LSB)",
                self.edges_over_lmax
            ));
        }
        v
    }
}

fn ceil_log2(x: f64) -> f64 {
    if x <= 1.0 {
        0.0
    } else {
        x.log2().ceil()
    }
}

/// Decodes the whole file from `r` (its stored size `file_bytes`) and
/// measures its budget.
pub fn verify<R: Read>(r: R, file_bytes: u64) -> Result<BudgetReport, FormatError> {
    let mut reader = BlockReader::open(r)?;
    let header = reader.header().clone();
    let m = header.m;
    let mut triangles = 0u64;
    let mut blocks = 0u64;
    let mut payload_bits = 0u64;
    let mut escapes = 0u64;
    let mut records = 0u64;
    let mut max_edge2 = 0i64;
    let lim = m + 3f64.sqrt();
    let lim2 = lim * lim;
    let mut over = 0u64;
    let mut sum_resid = 0u64;
    let mut max_resid = 0u32;
    let mut max_block = 0u64;
    for b in &mut reader {
        let b = b?;
        blocks += 1;
        triangles += b.triangles.len() as u64;
        payload_bits += b.stats.payload_bits;
        escapes += b.stats.escapes as u64;
        records += b.triangles.len() as u64 - b.stats.strips as u64;
        sum_resid += b.stats.widths.resid as u64;
        max_resid = max_resid.max(b.stats.widths.resid);
        max_block = max_block.max(b.triangles.len() as u64 * DECODED_TRIANGLE_BYTES);
        for t in &b.triangles {
            for k in 0..3 {
                let (p, q) = (t[k], t[(k + 1) % 3]);
                let d2: i64 = (0..3).map(|a| (p[a] as i64 - q[a] as i64).pow(2)).sum();
                max_edge2 = max_edge2.max(d2);
                if d2 as f64 > lim2 {
                    over += 1;
                }
            }
        }
    }
    let raw_bytes = reader.offset();
    let _ = reader.totals();
    let t = triangles.max(1) as f64;
    let n16 = ceil_log2(header.l_ts_m / header.lattice.dl_m);
    let n18 = ceil_log2(m);
    let mut fields = vec![
        FieldBudget {
            field: "n_vertex (base coordinate)",
            formula: "(16)",
            called_for_bits: n16,
            used_bits: header.n_vertex as f64,
            used_max_bits: header.n_vertex as f64,
        },
        FieldBudget {
            field: "n_offset (offset component, magnitude)",
            formula: "(18)",
            called_for_bits: n18,
            used_bits: match header.profile {
                crate::Profile::Paper => header.paper_offset_bits as f64,
                crate::Profile::Compact | crate::Profile::Compact2 => {
                    sum_resid as f64 / blocks.max(1) as f64
                }
            },
            used_max_bits: match header.profile {
                crate::Profile::Paper => header.paper_offset_bits as f64,
                crate::Profile::Compact | crate::Profile::Compact2 => max_resid as f64,
            },
        },
    ];
    let record_budget_bits = 3 * n18 as u32 + 1;
    let bpt = file_bytes as f64 * 8.0 / t;
    fields.push(FieldBudget {
        field: "record per triangle (VT)",
        formula: "(2), (18)",
        called_for_bits: record_budget_bits as f64,
        used_bits: bpt,
        used_max_bits: bpt,
    });
    let lmax1 = header
        .view
        .map(|v| 2.0 * v.dmin_m * (v.alpha_rad / 2.0).tan());
    let bandwidth = header.view.map(|v| file_bytes as f64 / v.frame_period_s);
    let _ = (HEADER_BYTES, BLOCK_HEADER_BYTES);
    Ok(BudgetReport {
        lmax_condition1_m: lmax1,
        fields,
        record_budget_bits,
        triangles,
        blocks,
        file_bytes,
        raw_bytes,
        bits_per_triangle: bpt,
        payload_bits_per_triangle: payload_bits as f64 / t,
        bytes_per_triangle: file_bytes as f64 / t,
        escapes,
        escape_fraction: escapes as f64 / records.max(1) as f64,
        max_edge_lsb: (max_edge2 as f64).sqrt(),
        edges_over_lmax: over,
        memory_packed_bytes: file_bytes,
        memory_decoded_bytes: triangles * DECODED_TRIANGLE_BYTES,
        bandwidth_bytes_per_s: bandwidth,
        max_block_decoded_bytes: max_block,
        header,
    })
}
