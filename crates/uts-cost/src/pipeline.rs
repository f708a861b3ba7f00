//! Cycle-level model of the special processor's pipeline (method.md §9, the
//! article's Fig. 3), driven by a real triangle stream.
//!
//! One unit is a 5-stage pipeline fed by a continuous stream of triangle
//! records:
//!
//! | stage | work | clocks |
//! |---|---|---|
//! | 1 `V` | vertex processing; normal and `t` beside it | 1 per triangle |
//! | 2 `S` | Sierpinski subdivision, all children at once | 1 per batch of `lanes` children (at least 1) |
//! | 3 `I` | intersection test (7), one child per lane | 1 per batch |
//! | 4 `P` | hit ray (8), nearest-vertex `t` (9), (10) | 1 per batch |
//! | 5 `W` | frame-buffer write (12) with depth test | 1 per batch |
//!
//! Assumptions (documented defaults, all overridable):
//! - every stage has a one-triangle (one-batch) register; a stage passes its
//!   item on when the next register is free (no FIFOs between stages);
//! - stage 2 has `lanes` child outputs; a triangle with more leaf children
//!   than lanes holds stage 2 for `ceil(leaves / lanes)` clocks and stalls
//!   stage 1 and the input meanwhile (a *subdivision stall*); a triangle with
//!   no child to test (culled at stage 1, or every child off the grid) still
//!   spends one clock in every stage, as an empty batch;
//! - the input bus delivers `bus_bits_per_clock` bits per clock per unit
//!   into an input buffer of `input_buffer_bits`; a triangle enters stage 1
//!   when its whole record has arrived (otherwise a *bus stall*);
//!   `None` means an unlimited bus;
//! - `units` identical units take the stream's triangles round-robin, each
//!   with its own frame-buffer port (writes are an atomic minimum, so the
//!   order between units does not matter) and an equal share of the bus.

use serde::Serialize;

use crate::datapath::TriangleWork;
use crate::error::{check_at_least, CostError};

/// The hardware configuration.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Hardware {
    /// Parallel units (default 1).
    pub units: u32,
    /// Child lanes of stages 3-5 per unit (default 16: a triangle split to
    /// two levels in one clock).
    pub lanes: u32,
    /// Input bus bits per clock per unit; `None` (default) is unlimited.
    pub bus_bits_per_clock: Option<f64>,
    /// Input buffer per unit, bits (default 1024).
    pub input_buffer_bits: f64,
}

impl Default for Hardware {
    fn default() -> Self {
        Hardware {
            units: 1,
            lanes: 16,
            bus_bits_per_clock: None,
            input_buffer_bits: 1024.0,
        }
    }
}

impl Hardware {
    /// Most units, and most lanes per unit, the model accepts.
    pub const MAX_PARALLEL: u32 = 1 << 16;

    /// Checks the configuration.
    pub fn validate(&self) -> Result<(), CostError> {
        for (name, v) in [("units", self.units), ("lanes", self.lanes)] {
            if !(1..=Self::MAX_PARALLEL).contains(&v) {
                return Err(CostError::Parameter {
                    name,
                    value: v as f64,
                    hint: "between 1 and 65536",
                });
            }
        }
        if let Some(b) = self.bus_bits_per_clock {
            check_at_least("bus-bits-per-clock", b, 1e-9, "a positive finite width")?;
        }
        check_at_least(
            "input-buffer-bits",
            self.input_buffer_bits,
            1.0,
            "a positive finite size",
        )?;
        Ok(())
    }
}

/// One triangle as the pipeline sees it: its record size and its work.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StreamItem {
    /// Bits of its record on the bus.
    pub record_bits: f64,
    /// What the datapath did with it.
    pub work: TriangleWork,
}

/// What a simulated frame cost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct PipelineReport {
    /// Triangles streamed.
    pub triangles: u64,
    /// Clocks until the last unit's last write (the frame's time).
    pub clocks: u64,
    /// Triangles per clock, all units together.
    pub triangles_per_clock: f64,
    /// Clocks per triangle per unit: `clocks * units / triangles`.
    pub clocks_per_triangle_per_unit: f64,
    /// Clocks stage 1 held a triangle it could not pass on because stage 2
    /// was still emitting children (summed over units).
    pub subdivision_stall_clocks: u64,
    /// Clocks stage 1 was empty because the next record had not arrived yet.
    pub bus_stall_clocks: u64,
    /// Child batches issued to stages 3-5.
    pub batches: u64,
    /// Share of child lanes busy in issued batches.
    pub lane_utilisation: f64,
    /// Pipeline fill and drain: the last clock minus the busiest unit's
    /// stage-1 clocks.
    pub fill_drain_clocks: u64,
}

#[derive(Clone, Copy)]
struct InS {
    batches_left: u32,
    /// No child to test: one empty batch flows through stages 3-5.
    empty: bool,
}

/// Simulates one unit on its share of the stream, clock by clock.
fn unit(
    items: &[StreamItem],
    hw: &Hardware,
    bus_per_clock: Option<f64>,
) -> (u64, u64, u64, u64, u64) {
    let lanes = hw.lanes.max(1);
    let mut next = 0usize; // next item to enter stage 1
    let mut buffered = 0.0f64; // bits arrived for items not yet in stage 1
    let mut v: Option<u32> = None; // stage 1 holds: batches the triangle needs
    let mut s: Option<InS> = None;
    // Stages 3 and 4 hold a batch; stage 5 writes the batch stage 4 held
    // the clock before, so it needs no register of its own here.
    let mut i = false;
    let mut p: bool;
    let (mut clock, mut sub_stall, mut bus_stall, mut batches, mut v_busy) =
        (0u64, 0u64, 0u64, 0u64, 0u64);
    if items.is_empty() {
        return (0, 0, 0, 0, 0);
    }
    loop {
        clock += 1;
        // Bus: bits arrive for the records ahead.
        if let Some(b) = bus_per_clock {
            buffered = (buffered + b).min(hw.input_buffer_bits.max(b));
        }
        // Back to front: 4 -> 5 (written this clock), 3 -> 4.
        p = i;
        i = false;
        // Stage 2 emits one batch to stage 3 (an empty one for a triangle
        // with nothing to test).
        if let Some(mut st) = s {
            i = true;
            batches += u64::from(!st.empty);
            st.batches_left -= 1;
            s = if st.batches_left == 0 { None } else { Some(st) };
        }
        // Stage 1 -> stage 2.
        if let Some(b) = v {
            if s.is_none() {
                s = Some(InS {
                    batches_left: b.max(1),
                    empty: b == 0,
                });
                v = None;
            } else {
                sub_stall += 1;
            }
        }
        // Input -> stage 1.
        if v.is_none() && next < items.len() {
            let need = items[next].record_bits;
            let ok = match bus_per_clock {
                None => true,
                Some(_) => buffered >= need,
            };
            if ok {
                if bus_per_clock.is_some() {
                    buffered -= need;
                }
                let leaves = items[next].work.leaves;
                v = Some(leaves.div_ceil(lanes));
                v_busy += 1;
                next += 1;
            } else {
                bus_stall += 1;
            }
        }
        // The frame ends in the clock in which the last batch is written.
        if next >= items.len() && v.is_none() && s.is_none() && !i && !p {
            break;
        }
    }
    (clock, sub_stall, bus_stall, batches, v_busy)
}

/// Simulates `units` units on a stream.
pub fn simulate(items: &[StreamItem], hw: &Hardware) -> Result<PipelineReport, CostError> {
    hw.validate()?;
    let units = hw.units as usize;
    let bus = hw.bus_bits_per_clock;
    let mut r = PipelineReport {
        triangles: items.len() as u64,
        ..PipelineReport::default()
    };
    let mut leaves = 0u64;
    let mut busiest_v = 0u64;
    for u in 0..units {
        let share: Vec<StreamItem> = items.iter().skip(u).step_by(units).copied().collect();
        let (clocks, sub, bus_s, batches, v_busy) = unit(&share, hw, bus);
        r.clocks = r.clocks.max(clocks);
        r.subdivision_stall_clocks += sub;
        r.bus_stall_clocks += bus_s;
        r.batches += batches;
        busiest_v = busiest_v.max(v_busy + sub);
        leaves += share.iter().map(|x| x.work.leaves as u64).sum::<u64>();
    }
    r.lane_utilisation = if r.batches == 0 {
        0.0
    } else {
        leaves as f64 / (r.batches as f64 * hw.lanes as f64)
    };
    if r.clocks > 0 {
        r.triangles_per_clock = r.triangles as f64 / r.clocks as f64;
    }
    if r.triangles > 0 {
        r.clocks_per_triangle_per_unit = r.clocks as f64 * hw.units as f64 / r.triangles as f64;
    }
    r.fill_drain_clocks = r.clocks.saturating_sub(busiest_v);
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn item(leaves: u32, bits: f64) -> StreamItem {
        StreamItem {
            record_bits: bits,
            work: TriangleWork {
                drawn: true,
                leaves,
                hits: leaves,
                ..TriangleWork::default()
            },
        }
    }

    #[test]
    fn a_full_stream_of_small_triangles_runs_at_one_per_clock_after_fill() {
        let items = vec![item(1, 16.0); 1000];
        let r = simulate(&items, &Hardware::default()).unwrap();
        // 5 stages: the last triangle leaves 4 clocks after it entered.
        assert_eq!(r.clocks, 1000 + 4);
        assert_eq!(r.subdivision_stall_clocks, 0);
        assert_eq!(r.bus_stall_clocks, 0);
    }

    #[test]
    fn more_children_than_lanes_stall_stage_1() {
        let hw = Hardware {
            lanes: 4,
            ..Hardware::default()
        };
        // 16 children on 4 lanes: 4 clocks in stage 2 per triangle.
        let r = simulate(&vec![item(16, 16.0); 100], &hw).unwrap();
        assert_eq!(r.batches, 400);
        assert!((r.clocks_per_triangle_per_unit - 4.0).abs() < 0.1, "{r:?}");
        assert!(r.subdivision_stall_clocks >= 290, "{r:?}");
        assert_eq!(r.lane_utilisation, 1.0);
    }

    #[test]
    fn a_narrow_bus_limits_the_rate_to_its_bits_per_clock() {
        let hw = Hardware {
            bus_bits_per_clock: Some(8.0),
            ..Hardware::default()
        };
        // 16-bit records over 8 bits a clock: one triangle every 2 clocks.
        let r = simulate(&vec![item(1, 16.0); 500], &hw).unwrap();
        assert!((r.clocks_per_triangle_per_unit - 2.0).abs() < 0.02, "{r:?}");
        assert!(r.bus_stall_clocks >= 499);
    }

    #[test]
    fn units_share_the_stream() {
        let hw = Hardware {
            units: 4,
            ..Hardware::default()
        };
        let r = simulate(&vec![item(1, 16.0); 4000], &hw).unwrap();
        assert_eq!(r.clocks, 1000 + 4);
        assert!((r.triangles_per_clock - 4000.0 / 1004.0).abs() < 1e-12);
    }

    proptest::proptest! {
        /// Bounds every schedule obeys: at least one clock per triangle per
        /// unit and one per batch per unit; exactly `ceil(N / U) + 4` when no
        /// triangle needs more than one batch and the bus is unlimited.
        #[test]
        fn clocks_obey_their_bounds(
            leaves in proptest::collection::vec(0u32..40, 1..300), lanes in 1u32..20, units in 1u32..5,
        ) {
            let items: Vec<_> = leaves.iter().map(|&l| item(l, 16.0)).collect();
            let hw = Hardware { units, lanes, ..Hardware::default() };
            let r = simulate(&items, &hw).unwrap();
            let n = items.len() as u64;
            let per_unit = n.div_ceil(units as u64);
            proptest::prop_assert!(r.clocks >= per_unit);
            let batches: u64 = leaves.iter().map(|&l| l.div_ceil(lanes) as u64).sum();
            proptest::prop_assert_eq!(r.batches, batches);
            proptest::prop_assert!(r.clocks * units as u64 >= batches);
            if leaves.iter().all(|&l| l <= lanes) {
                proptest::prop_assert_eq!(r.clocks, per_unit + 4);
                proptest::prop_assert_eq!(r.subdivision_stall_clocks, 0);
            }
        }
    }

    #[test]
    fn triangles_with_nothing_to_test_still_take_their_clock() {
        let one = simulate(&[item(0, 16.0)], &Hardware::default()).unwrap();
        assert_eq!(one.clocks, 5);
        let r = simulate(&vec![item(0, 16.0); 10], &Hardware::default()).unwrap();
        assert_eq!(r.batches, 0);
        assert!(r.clocks >= 10);
        assert!(simulate(
            &[],
            &Hardware {
                lanes: 0,
                ..Hardware::default()
            }
        )
        .is_err());
    }
}
