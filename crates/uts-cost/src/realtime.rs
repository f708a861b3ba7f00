//! What the special processor needs for 30 frames per second on the
//! article's Table 2 scenes (human: 1.1e6 triangles, aircraft: 4.2e6, each
//! at its distances and supersampling degrees), from clocks per triangle
//! measured by simulating a real stream in the same geometry.
//!
//! Per Table 2 row (distance `D`, `N_sub` samples per pixel), the stream is
//! simulated with the camera at `D / Dmin` times the stream's own default
//! distance, at `N_sub` samples per pixel: a UTS made for `Dmin` then has
//! the same triangle-to-sample size ratio as the article's object at `D`,
//! so the measured clocks per triangle carry over. Then, with `N_t` the
//! row's triangle count (all of the object is streamed, as in the article)
//! and `c` the measured clocks per triangle per unit:
//!
//! ```text
//! clock needed with U units     f = N_t c fps / U
//! units needed at clock F       U = ceil(N_t c fps / F)
//! bus bandwidth                 B = N_t b fps / 8   bytes/s
//! ```
//!
//! with `b` the stream's measured bits per triangle, beside the article's
//! 16-bit record and Table 2's 4 bytes per triangle.

use serde::Serialize;

use crate::error::CostError;
use crate::simulate::SimulationReport;

/// Frames per second the article aims at (`T_frame` = 33 ms).
pub const TARGET_FPS: f64 = 30.0;

/// One row of Table 2 to meet.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Table2Target {
    /// "human" or "aircraft".
    pub object: &'static str,
    /// `N_t` as printed.
    pub n_t: f64,
    /// `Dmin`, metres.
    pub dmin_m: f64,
    /// `D`, metres.
    pub d_m: f64,
    /// Samples per pixel `N_sub`.
    pub n_sub: u32,
    /// `N_t^max` as printed (triangles after on-the-fly subdivision).
    pub n_t_max_printed: f64,
}

impl Table2Target {
    /// The camera distance factor `D / Dmin`.
    pub fn distance_scale(&self) -> f64 {
        self.d_m / self.dmin_m
    }
}

/// Table 2's rows, from `uts_view::tables::table2` (printed values).
pub fn table2_targets() -> Vec<Table2Target> {
    let t = uts_view::tables::table2();
    t.objects
        .iter()
        .flat_map(|o| {
            o.rows.iter().map(move |r| Table2Target {
                object: o.name,
                n_t: o.n_t.printed_value,
                dmin_m: o.dmin_m,
                d_m: r.d_m,
                n_sub: r.n_sub,
                n_t_max_printed: r.n_t_max.printed_value,
            })
        })
        .collect()
}

/// What one Table 2 row needs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RealtimeRow {
    /// The row.
    pub target: Table2Target,
    /// Measured clocks per triangle per unit on the stream.
    pub clocks_per_triangle: f64,
    /// Measured leaf children per streamed triangle.
    pub children_per_triangle: f64,
    /// `N_t^max` this measurement implies: `N_t x` children per drawn
    /// triangle (the article's column counts the object's triangles after
    /// subdivision).
    pub n_t_max_measured: f64,
    /// Share of stage-1 clocks lost to subdivision stalls.
    pub subdivision_stall_share: f64,
    /// Clock needed for the target frame rate with the configured units, Hz.
    pub clock_hz_needed: f64,
    /// Units needed at the configured clock.
    pub units_needed: u64,
    /// Bus bandwidth at the stream's measured bits per triangle, bytes/s.
    pub bus_bytes_per_s: f64,
    /// ... at the article's 16-bit record, bytes/s.
    pub bus_bytes_per_s_16_bit: f64,
    /// ... at Table 2's 4 bytes per triangle, bytes/s.
    pub bus_bytes_per_s_4_byte: f64,
}

/// The hardware budget for one row from its simulation.
pub fn realtime_row(
    target: &Table2Target,
    sim: &SimulationReport,
    units: u32,
    clock_hz: f64,
    fps: f64,
) -> Result<RealtimeRow, CostError> {
    crate::error::check_at_least("clock-mhz", clock_hz, 1.0, "a positive finite clock")?;
    crate::error::check_at_least("fps", fps, 1e-9, "a positive finite frame rate")?;
    let c = sim.pipeline.clocks_per_triangle_per_unit;
    let streamed = sim.pipeline.triangles.max(1) as f64;
    let drawn = sim.work.drawn.max(1) as f64;
    let per_frame = target.n_t * c * fps;
    let bits = sim.work.bits_per_triangle;
    let v_clocks = (sim.pipeline.triangles + sim.pipeline.subdivision_stall_clocks).max(1) as f64;
    Ok(RealtimeRow {
        target: *target,
        clocks_per_triangle: c,
        children_per_triangle: sim.work.leaves as f64 / streamed,
        n_t_max_measured: target.n_t * sim.work.leaves as f64 / drawn,
        subdivision_stall_share: sim.pipeline.subdivision_stall_clocks as f64 / v_clocks,
        clock_hz_needed: per_frame / units.max(1) as f64,
        units_needed: (per_frame / clock_hz).ceil() as u64,
        bus_bytes_per_s: target.n_t * bits * fps / 8.0,
        bus_bytes_per_s_16_bit: target.n_t * 2.0 * fps,
        bus_bytes_per_s_4_byte: target.n_t * 4.0 * fps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table2_rows_are_the_articles() {
        let t = table2_targets();
        assert_eq!(t.len(), 7);
        let human: Vec<_> = t.iter().filter(|r| r.object == "human").collect();
        assert_eq!(human.len(), 3);
        assert_eq!(human[0].n_t, 1.1e6);
        assert_eq!(human[1].n_sub, 4);
        assert_eq!(human[1].n_t_max_printed, 4.4e6);
        let air: Vec<_> = t.iter().filter(|r| r.object == "aircraft").collect();
        assert_eq!(air[0].n_t, 4.2e6);
        assert_eq!(air[3].n_sub, 16);
        assert_eq!(air[3].distance_scale(), 4.5);
    }
}
