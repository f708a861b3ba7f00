//! The budget of one object under a view profile: every quantity of
//! method.md §4 and §5 for a given size and area — `Dmin` (15), `Lmax` (1),
//! `dl` (17), `n_vertex` (16), `n_offset` (18), the record a signed offset
//! really needs, the ideal triangle count (19), the packed footprint, the
//! bandwidth per frame (20), and how many such objects each bus of Table 1
//! carries per frame.

use serde::Serialize;

use crate::bus::{Bus, MB_BYTES, MIB_BYTES, TABLE1_BUSES};
use crate::formulas;
use crate::object_size::ObjectSize;
use crate::profile::{DminSource, ViewError, ViewProfile};
use crate::record::{RecordBits, ARTICLE_RECORD_BITS};

/// Bytes per triangle behind Table 2's `B_data` column (4, where the text
/// says `VT` = 2 bytes; method.md §5).
pub const TABLE2_BYTES_PER_TRIANGLE: f64 = 4.0;

/// How many objects of one layout a bus carries per frame.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BusFit {
    /// Bus name (Table 1).
    pub bus: &'static str,
    /// Bus bandwidth, bytes per second.
    pub bus_bytes_per_s: f64,
    /// Whole objects per frame: `floor(bus * T_frame / bytes_per_frame)`.
    pub objects_per_frame: f64,
}

/// Cost of the packed form for one record size.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LayoutCost {
    /// Which layout: `article_16_bit`, `needed_bit_packed`, `table2_4_byte`.
    pub layout: &'static str,
    /// Bits per following-triangle record.
    pub record_bits: u32,
    /// Bytes of `N_t` records, bit-packed: `ceil(N_t * bits / 8)` (strip
    /// starts not included; see [`Budget::base_triangle_bits`]).
    pub records_bytes: f64,
    /// Bytes sent per frame (the records, once).
    pub bytes_per_frame: f64,
    /// Formula (20), bytes per second.
    pub bandwidth_bytes_per_s: f64,
    /// The same in decimal MB/s.
    pub bandwidth_mb_per_s: f64,
    /// The same in MiB/s.
    pub bandwidth_mib_per_s: f64,
    /// Objects per frame on each bus of Table 1.
    pub buses: Vec<BusFit>,
}

/// Everything the method says about one object under one profile.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Budget {
    /// The object's size and area.
    pub object: ObjectSize,
    /// `Dmin`, metres.
    pub dmin_m: f64,
    /// Whether `Dmin` was given or fitted by (15).
    pub dmin_source: DminSource,
    /// The allowed angular error used, radians.
    pub alpha_rad: f64,
    /// Positioning coefficient `M`.
    pub m: f64,
    /// Frame period, seconds.
    pub frame_s: f64,
    /// Condition (1): longest edge allowed, metres.
    pub lmax_m: f64,
    /// Formula (17): LSB weight, metres.
    pub dl_m: f64,
    /// Formula (16): bits per vertex coordinate, `ceil(log2(l_TS / dl))`.
    pub n_vertex_bits: u32,
    /// Bits an unsigned coordinate needs along each axis to hold every
    /// lattice value of the object's extent (when the extent is known).
    pub axis_lattice_bits: Option<[u32; 3]>,
    /// Formula (18): magnitude bits per offset component.
    pub n_offset_bits: u32,
    /// The following-triangle record, signed offset and strip control.
    pub record: RecordBits,
    /// One strip start (base triangle `V1, V2, V3` of (2)), bits: `9 * n_vertex`.
    pub base_triangle_bits: u32,
    /// Formula (19): ideal triangle count.
    pub ideal_triangles: f64,
    /// Footprint and bandwidth for the article's record, the needed one and
    /// Table 2's 4 bytes.
    pub layouts: Vec<LayoutCost>,
}

/// Triangles and levels of uniform midpoint subdivision to reach `Lmax`
/// from a mesh's longest edge.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SubdivisionEstimate {
    /// The mesh's longest edge, metres.
    pub max_edge_m: f64,
    /// Whether every edge is already at most `Lmax`.
    pub is_ultimate: bool,
    /// Levels (each halves edges, multiplies triangles by 4):
    /// `ceil(log2(max_edge / Lmax))`.
    pub levels: u32,
    /// Triangles after that many uniform levels: `T * 4^levels`.
    pub triangles_after: f64,
    /// `triangles_after / ideal_triangles` (1 is the ideal of (19)).
    pub ratio_to_ideal: f64,
}

impl Budget {
    /// The budget of `object` under `profile`. `Dmin` is the profile's or
    /// else formula (15) for `object.l_ts_m`.
    pub fn compute(profile: &ViewProfile, object: &ObjectSize) -> Result<Budget, ViewError> {
        for (name, v) in [
            ("object size l_TS", object.l_ts_m),
            ("object area", object.area_m2),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1e18) {
                return Err(ViewError::OutOfRange {
                    name,
                    value: v,
                    expected: "(0, 1e18] m or m^2".into(),
                });
            }
        }
        let (dmin_m, dmin_source) = match (profile.dmin_m, profile.dmin_source) {
            (Some(d), Some(s)) => (d, s),
            (Some(d), None) => (d, DminSource::Explicit),
            (None, _) => (
                formulas::dmin_fit_m(object.l_ts_m, profile.beta_rad),
                DminSource::FitToScreen,
            ),
        };
        let lmax_m = formulas::lmax_m(dmin_m, profile.alpha_rad);
        let dl_m = formulas::dl_m(lmax_m, profile.m);
        let n_vertex_bits = formulas::n_vertex_bits(object.l_ts_m, dl_m);
        let record = RecordBits::for_m(profile.m);
        let ideal = formulas::ideal_triangle_count(object.area_m2, lmax_m);
        let layouts = [
            ("article_16_bit", ARTICLE_RECORD_BITS),
            ("needed_bit_packed", record.needed_bits),
            ("table2_4_byte", (TABLE2_BYTES_PER_TRIANGLE * 8.0) as u32),
        ]
        .into_iter()
        .map(|(layout, bits)| layout_cost(layout, bits, ideal, profile.frame_s))
        .collect();
        Ok(Budget {
            object: *object,
            dmin_m,
            dmin_source,
            alpha_rad: profile.alpha_rad,
            m: profile.m,
            frame_s: profile.frame_s,
            lmax_m,
            dl_m,
            n_vertex_bits,
            axis_lattice_bits: object
                .extent_m
                .map(|e| e.map(|x| formulas::lattice_bits(x, dl_m))),
            n_offset_bits: formulas::n_offset_bits(lmax_m, dl_m),
            record,
            base_triangle_bits: 9 * n_vertex_bits,
            ideal_triangles: ideal,
            layouts,
        })
    }

    /// Uniform midpoint levels from a mesh of `triangles` triangles whose
    /// longest edge is `max_edge_m` to this budget's `Lmax`.
    pub fn subdivision_estimate(&self, max_edge_m: f64, triangles: usize) -> SubdivisionEstimate {
        let levels = formulas::ceil_log2(max_edge_m / self.lmax_m);
        let after = formulas::sierpinski_triangle_count(triangles as f64, levels);
        SubdivisionEstimate {
            max_edge_m,
            is_ultimate: max_edge_m <= self.lmax_m,
            levels,
            triangles_after: after,
            ratio_to_ideal: after / self.ideal_triangles,
        }
    }
}

/// Footprint, bandwidth (20) and bus fit of `n_triangles` records of
/// `record_bits` bits each, sent once per `frame_s`.
pub fn layout_cost(
    layout: &'static str,
    record_bits: u32,
    n_triangles: f64,
    frame_s: f64,
) -> LayoutCost {
    let bytes = (n_triangles * record_bits as f64 / 8.0).ceil();
    let bw = formulas::bandwidth_bytes_per_s(n_triangles, record_bits as f64 / 8.0, frame_s);
    LayoutCost {
        layout,
        record_bits,
        records_bytes: bytes,
        bytes_per_frame: bytes,
        bandwidth_bytes_per_s: bw,
        bandwidth_mb_per_s: bw / MB_BYTES,
        bandwidth_mib_per_s: bw / MIB_BYTES,
        buses: TABLE1_BUSES
            .iter()
            .map(|b| bus_fit(b, bytes, frame_s))
            .collect(),
    }
}

/// Whole objects of `bytes_per_frame` that `bus` carries in one frame.
pub fn bus_fit(bus: &Bus, bytes_per_frame: f64, frame_s: f64) -> BusFit {
    BusFit {
        bus: bus.name,
        bus_bytes_per_s: bus.bytes_per_s,
        objects_per_frame: (bus.bytes_per_s * frame_s / bytes_per_frame).floor(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::ViewSpec;

    #[test]
    fn article_example_at_the_limit_of_15() {
        // Human-sized object, Dmin fitted by (15): l_TS / dl is then
        // M tan(beta/2) / tan(alpha/2) = 20153.7 whatever the size.
        let p = ViewProfile::article();
        let b = Budget::compute(&p, &ObjectSize::new(1.8, 1.8)).unwrap();
        assert_eq!(b.dmin_source, DminSource::FitToScreen);
        assert!((b.dmin_m - 2.286_43).abs() < 1e-5);
        assert_eq!(b.n_vertex_bits, 15);
        assert_eq!(b.n_offset_bits, 5);
        assert_eq!(b.record.needed_bits, 19);
        assert_eq!(b.base_triangle_bits, 135);
        assert!((b.lmax_m / b.dl_m - 25.0).abs() < 1e-12);
    }

    #[test]
    fn table_2_human_through_the_budget() {
        let p = ViewSpec {
            dmin_m: Some(2.0),
            ..ViewSpec::default()
        }
        .resolve(None)
        .unwrap();
        let b = Budget::compute(&p, &ObjectSize::new(1.8, 1.8)).unwrap();
        assert!((b.ideal_triangles - 1.089_71e6).abs() < 10.0);
        let t2 = b
            .layouts
            .iter()
            .find(|l| l.layout == "table2_4_byte")
            .unwrap();
        // 1.08971e6 * 4 B / 0.033 s / 2^20 = 125.97 MiB/s.
        assert!(
            (t2.bandwidth_mib_per_s - 125.97).abs() < 0.01,
            "{}",
            t2.bandwidth_mib_per_s
        );
        // FB-DIMM: 21504e6 * 0.033 / 4.35884e6 B = 162.8 -> 162 humans.
        assert_eq!(t2.buses[5].objects_per_frame, 162.0);
        let a16 = &b.layouts[0];
        assert_eq!(a16.records_bytes, (b.ideal_triangles * 2.0).ceil());
        assert_eq!(a16.buses[5].objects_per_frame, 325.0);
    }

    #[test]
    fn subdivision_estimate_counts_levels() {
        let p = ViewSpec {
            dmin_m: Some(2.0),
            ..ViewSpec::default()
        }
        .resolve(None)
        .unwrap();
        let b = Budget::compute(&p, &ObjectSize::new(1.0, 1.0)).unwrap();
        let e = b.subdivision_estimate(b.lmax_m * 5.0, 10);
        assert_eq!(
            (e.levels, e.triangles_after, e.is_ultimate),
            (3, 640.0, false)
        );
        assert!(b.subdivision_estimate(b.lmax_m, 10).is_ultimate);
    }

    #[test]
    fn bad_object_is_an_error() {
        let p = ViewProfile::article();
        assert!(Budget::compute(&p, &ObjectSize::new(0.0, 1.0)).is_err());
        assert!(Budget::compute(&p, &ObjectSize::new(1.0, f64::NAN)).is_err());
    }
}
