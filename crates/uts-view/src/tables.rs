//! Tables 1 and 2 of the article recomputed from first principles, each
//! cell beside the printed value with its relative difference (method.md §5).
//!
//! Table 1: `N_t = B * T_frame / VT` (20) with `VT = 2` bytes, `MB = 10^6 B`,
//! `T_frame = 33 ms`.
//!
//! Table 2, per object of area `S` at `Dmin` on the article's screen
//! (1024 x 768, `alpha = 1/1024 rad`):
//! - `N_t` by (19) with `Lmax` by (1), over the *whole* area `S` (the
//!   printed values follow from `S`, not from the visible `0.25 S`, which
//!   would give a quarter of them);
//! - `B_data = N_t * 4 B / T_frame` in MiB/s: Table 2 assumes 4 bytes per
//!   triangle although the text says 2, and its megabyte is 2^20 bytes. The
//!   printed cells are computed from the *rounded* `N_t` (1.1e6, 4.2e6), so
//!   both the value from our `N_t` and the value chained from the printed
//!   `N_t` are shown;
//! - `sigma`, the share of the screen the object covers at distance `D`:
//!   its visible (projected) area `0.25 S` over the screen's area at `D`,
//!   `W * H * (2 D tan(alpha / 2))^2`. The article does not say how it got
//!   its sigma; the printed cells imply a screen area of about `0.53 D^2`
//!   instead of this model's `0.75 D^2` (the coefficient implied by each
//!   printed cell is reported), and the human at 5 m disagrees with the
//!   other four cells under any constant;
//! - `N_t^max = N_t * 4^k` with `k` Sierpinski levels from condition (13)
//!   ([`formulas::sierpinski_levels`], whose docs give the derivation), plus
//!   the continuous lower bound `N_t * max(1, N_sub (Dmin / D)^2)`.
//!   The aircraft cell at `D = 20 m`, `N_sub = 4` is printed 16.4e6 where
//!   `4 x 4.2e6 = 16.8e6`; it is flagged.

use serde::Serialize;

use crate::budget::TABLE2_BYTES_PER_TRIANGLE;
use crate::bus::{Bus, MB_BYTES, MIB_BYTES, TABLE1_BUSES};
use crate::formulas;
use crate::profile::{ViewProfile, ARTICLE_ALPHA_RAD, ARTICLE_FRAME_S};

/// Bytes per triangle that Table 1 and the text use (`VT = 16 bits`).
pub const TABLE1_BYTES_PER_TRIANGLE: f64 = 2.0;

/// Share of an object's area that Table 2 takes as visible (its projection).
pub const TABLE2_VISIBLE_FRACTION: f64 = 0.25;

/// How a computed value compares with a printed one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Agreement {
    /// The computed value rounds to the printed digits.
    Rounded,
    /// The computed value truncates (but does not round) to the printed digits.
    Truncated,
    /// Neither: the cell disagrees and is flagged.
    Disagrees,
}

/// A printed cell of the article beside its recomputed value.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Cell {
    /// The value as the article prints it (decimal point, `e` for `x 10^`).
    pub printed: &'static str,
    /// The printed value as a number.
    pub printed_value: f64,
    /// One unit of the last printed digit.
    pub printed_unit: f64,
    /// The recomputed value.
    pub computed: f64,
    /// `(computed - printed) / printed`.
    pub rel_diff: f64,
    /// Whether the computed value reproduces the printed digits.
    pub agreement: Agreement,
}

impl Cell {
    /// Compares `computed` with the printed text (e.g. `"3.54e8"`, `"21"`).
    ///
    /// # Panics
    /// If `printed` is not a number; it is always one of this module's
    /// constants.
    pub fn new(printed: &'static str, computed: f64) -> Cell {
        let (printed_value, printed_unit) = parse_printed(printed).expect("a printed number");
        let tol = 1e-9 * printed_unit;
        let diff = computed - printed_value;
        let agreement = if diff.abs() <= 0.5 * printed_unit + tol {
            Agreement::Rounded
        } else if diff >= -tol && diff < printed_unit {
            Agreement::Truncated
        } else {
            Agreement::Disagrees
        };
        Cell {
            printed,
            printed_value,
            printed_unit,
            computed,
            rel_diff: diff / printed_value,
            agreement,
        }
    }

    /// True unless the cell disagrees.
    pub fn agrees(&self) -> bool {
        self.agreement != Agreement::Disagrees
    }
}

/// Parses a printed number (`"1.32e8"`, `"127.16"`) into its value and one
/// unit of its last digit (`1e6`, `0.01`).
pub fn parse_printed(text: &str) -> Option<(f64, f64)> {
    let (mantissa, exp) = match text.split_once(['e', 'E']) {
        Some((m, e)) => (m, e.parse::<i32>().ok()?),
        None => (text, 0),
    };
    let value: f64 = text.parse().ok()?;
    let decimals = mantissa.split_once('.').map_or(0, |(_, f)| f.len()) as i32;
    Some((value, 10f64.powi(exp - decimals)))
}

/// One row of Table 1.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table1Row {
    /// The bus.
    pub bus: Bus,
    /// Bandwidth in decimal MB/s.
    pub mb_per_s: f64,
    /// `N_t` at 2 bytes per triangle beside the printed value.
    pub n_t: Cell,
    /// `N_t` at Table 2's 4 bytes per triangle (not printed by the article).
    pub n_t_at_4_bytes: f64,
}

/// Table 1 recomputed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table1 {
    /// Frame period, seconds.
    pub frame_s: f64,
    /// Bytes per triangle, as the table prints (`VT`).
    pub bytes_per_triangle: f64,
    /// Bytes in the table's megabyte.
    pub megabyte_bytes: f64,
    /// The rows, in the article's order.
    pub rows: Vec<Table1Row>,
}

/// The printed `N_t` of Table 1, in [`TABLE1_BUSES`] order.
pub const TABLE1_PRINTED_NT: [&str; 6] = ["3.3e7", "6.6e7", "1.32e8", "1.4e8", "2.11e8", "3.54e8"];

/// Table 1 recomputed from the bus bandwidths.
pub fn table1() -> Table1 {
    let rows = TABLE1_BUSES
        .iter()
        .zip(TABLE1_PRINTED_NT)
        .map(|(bus, printed)| Table1Row {
            bus: *bus,
            mb_per_s: bus.mb_per_s(),
            n_t: Cell::new(
                printed,
                formulas::triangles_per_frame(
                    bus.bytes_per_s,
                    TABLE1_BYTES_PER_TRIANGLE,
                    ARTICLE_FRAME_S,
                ),
            ),
            n_t_at_4_bytes: formulas::triangles_per_frame(
                bus.bytes_per_s,
                TABLE2_BYTES_PER_TRIANGLE,
                ARTICLE_FRAME_S,
            ),
        })
        .collect();
    Table1 {
        frame_s: ARTICLE_FRAME_S,
        bytes_per_triangle: TABLE1_BYTES_PER_TRIANGLE,
        megabyte_bytes: MB_BYTES,
        rows,
    }
}

/// One printed distance row of Table 2 (input).
#[derive(Clone, Copy, Debug)]
struct PrintedRow {
    d_m: f64,
    sigma_pct: &'static str,
    n_sub: u32,
    n_t_max: &'static str,
}

/// One printed object of Table 2 (input).
#[derive(Clone, Copy, Debug)]
struct PrintedObject {
    name: &'static str,
    area_m2: f64,
    dmin_m: f64,
    n_t: &'static str,
    b_data_mib_per_s: &'static str,
    rows: &'static [PrintedRow],
}

const TABLE2_PRINTED: [PrintedObject; 2] = [
    PrintedObject {
        name: "human",
        area_m2: 1.8,
        dmin_m: 2.0,
        n_t: "1.1e6",
        b_data_mib_per_s: "127.16",
        rows: &[
            PrintedRow {
                d_m: 2.0,
                sigma_pct: "21",
                n_sub: 1,
                n_t_max: "1.1e6",
            },
            PrintedRow {
                d_m: 2.0,
                sigma_pct: "21",
                n_sub: 4,
                n_t_max: "4.4e6",
            },
            PrintedRow {
                d_m: 5.0,
                sigma_pct: "4",
                n_sub: 4,
                n_t_max: "1.1e6",
            },
        ],
    },
    PrintedObject {
        name: "aircraft",
        area_m2: 700.0,
        dmin_m: 20.0,
        n_t: "4.2e6",
        b_data_mib_per_s: "485.51",
        rows: &[
            PrintedRow {
                d_m: 20.0,
                sigma_pct: "83",
                n_sub: 1,
                n_t_max: "4.2e6",
            },
            PrintedRow {
                d_m: 20.0,
                sigma_pct: "83",
                n_sub: 4,
                n_t_max: "16.4e6",
            },
            PrintedRow {
                d_m: 45.0,
                sigma_pct: "16",
                n_sub: 4,
                n_t_max: "4.2e6",
            },
            PrintedRow {
                d_m: 90.0,
                sigma_pct: "4",
                n_sub: 16,
                n_t_max: "4.2e6",
            },
        ],
    },
];

/// One distance / supersampling row of Table 2.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table2Row {
    /// Distance from the centre of projection, metres.
    pub d_m: f64,
    /// Supersampling degree (sub-samples per pixel).
    pub n_sub: u32,
    /// Share of the screen, percent.
    pub sigma_pct: Cell,
    /// Screen area at distance `D` over `D^2` that the printed sigma implies:
    /// `0.25 S / (sigma D^2)` (this model: `W H (2 tan(alpha/2))^2`).
    pub implied_screen_area_per_d2: f64,
    /// Sierpinski levels by condition (13).
    pub sierpinski_levels: u32,
    /// `N_t^max` from the recomputed `N_t`.
    pub n_t_max: Cell,
    /// `N_t^max` chained from the printed `N_t` (`N_t printed * 4^k`).
    pub n_t_max_chained: Cell,
    /// The continuous lower bound `N_t max(1, N_sub (Dmin/D)^2)`.
    pub n_t_max_continuous: f64,
}

/// One object of Table 2.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table2Object {
    /// "human" or "aircraft".
    pub name: &'static str,
    /// Surface area `S`, m^2.
    pub area_m2: f64,
    /// `Dmin`, metres.
    pub dmin_m: f64,
    /// `Lmax` by (1), metres.
    pub lmax_m: f64,
    /// `N_t` by (19) over the whole area.
    pub n_t: Cell,
    /// `N_t` over the visible quarter only, for contrast (not what the table uses).
    pub n_t_visible_quarter: f64,
    /// `B_data` in MiB/s at 4 bytes per triangle from the recomputed `N_t`.
    pub b_data_mib_per_s: Cell,
    /// `B_data` in MiB/s at 4 bytes per triangle from the printed `N_t`.
    pub b_data_mib_per_s_chained: Cell,
    /// `B_data` at the text's 2 bytes per triangle, decimal MB/s.
    pub b_data_mb_per_s_at_2_bytes: f64,
    /// The distance rows.
    pub rows: Vec<Table2Row>,
    /// How many such objects each bus of Table 1 carries per frame, at 2 and
    /// at 4 bytes per triangle (the article concludes "about 100").
    pub objects_per_bus: Vec<ObjectsPerBus>,
}

/// Objects of one kind per frame on one bus.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ObjectsPerBus {
    /// Bus name.
    pub bus: &'static str,
    /// At 2 bytes per triangle.
    pub at_2_bytes: f64,
    /// At 4 bytes per triangle.
    pub at_4_bytes: f64,
}

/// Table 2 recomputed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table2 {
    /// The article's screen and error: 1024 x 768, `alpha = 1/1024 rad`.
    pub profile: ViewProfile,
    /// Number of rays `R`.
    pub rays: u64,
    /// Visible share of the area (0.25).
    pub visible_fraction: f64,
    /// Bytes per triangle behind `B_data` (4).
    pub bytes_per_triangle: f64,
    /// Bytes in `B_data`'s megabyte (2^20).
    pub megabyte_bytes: f64,
    /// Screen area at distance `D` over `D^2` in this model, `W H (2 tan(alpha/2))^2`.
    pub model_screen_area_per_d2: f64,
    /// The two objects.
    pub objects: Vec<Table2Object>,
}

/// Table 2 recomputed from `S`, `Dmin` and the article's screen.
pub fn table2() -> Table2 {
    let profile = ViewProfile::article();
    let frame_s = profile.frame_s;
    let [w, h] = profile.screen_px;
    let screen_per_d2 =
        w as f64 * h as f64 * formulas::pixel_size_m(1.0, ARTICLE_ALPHA_RAD).powi(2);
    let mib = |n_t: f64| {
        formulas::bandwidth_bytes_per_s(n_t, TABLE2_BYTES_PER_TRIANGLE, frame_s) / MIB_BYTES
    };
    let objects = TABLE2_PRINTED
        .iter()
        .map(|o| {
            let lmax = formulas::lmax_m(o.dmin_m, ARTICLE_ALPHA_RAD);
            let n_t = formulas::ideal_triangle_count(o.area_m2, lmax);
            let n_t_cell = Cell::new(o.n_t, n_t);
            let visible = TABLE2_VISIBLE_FRACTION * o.area_m2;
            let rows = o
                .rows
                .iter()
                .map(|r| {
                    let sigma = 100.0 * visible / (screen_per_d2 * r.d_m * r.d_m);
                    let sigma_cell = Cell::new(r.sigma_pct, sigma);
                    let k = formulas::sierpinski_levels(o.dmin_m, r.d_m, r.n_sub);
                    Table2Row {
                        d_m: r.d_m,
                        n_sub: r.n_sub,
                        implied_screen_area_per_d2: visible
                            / (sigma_cell.printed_value / 100.0 * r.d_m * r.d_m),
                        sigma_pct: sigma_cell,
                        sierpinski_levels: k,
                        n_t_max: Cell::new(r.n_t_max, formulas::sierpinski_triangle_count(n_t, k)),
                        n_t_max_chained: Cell::new(
                            r.n_t_max,
                            formulas::sierpinski_triangle_count(n_t_cell.printed_value, k),
                        ),
                        n_t_max_continuous: formulas::continuous_subdivided_count(
                            n_t, o.dmin_m, r.d_m, r.n_sub,
                        ),
                    }
                })
                .collect();
            let objects_per_bus = TABLE1_BUSES
                .iter()
                .map(|b| ObjectsPerBus {
                    bus: b.name,
                    at_2_bytes: (formulas::triangles_per_frame(
                        b.bytes_per_s,
                        TABLE1_BYTES_PER_TRIANGLE,
                        frame_s,
                    ) / n_t)
                        .floor(),
                    at_4_bytes: (formulas::triangles_per_frame(
                        b.bytes_per_s,
                        TABLE2_BYTES_PER_TRIANGLE,
                        frame_s,
                    ) / n_t)
                        .floor(),
                })
                .collect();
            Table2Object {
                name: o.name,
                area_m2: o.area_m2,
                dmin_m: o.dmin_m,
                lmax_m: lmax,
                n_t_visible_quarter: TABLE2_VISIBLE_FRACTION * n_t,
                b_data_mib_per_s: Cell::new(o.b_data_mib_per_s, mib(n_t)),
                b_data_mib_per_s_chained: Cell::new(
                    o.b_data_mib_per_s,
                    mib(n_t_cell.printed_value),
                ),
                b_data_mb_per_s_at_2_bytes: formulas::bandwidth_bytes_per_s(
                    n_t,
                    TABLE1_BYTES_PER_TRIANGLE,
                    frame_s,
                ) / MB_BYTES,
                n_t: n_t_cell,
                rows,
                objects_per_bus,
            }
        })
        .collect();
    Table2 {
        rays: profile.rays(),
        profile,
        visible_fraction: TABLE2_VISIBLE_FRACTION,
        bytes_per_triangle: TABLE2_BYTES_PER_TRIANGLE,
        megabyte_bytes: MIB_BYTES,
        model_screen_area_per_d2: screen_per_d2,
        objects,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_printed_digits() {
        assert_eq!(parse_printed("3.3e7"), Some((3.3e7, 1e6)));
        assert_eq!(parse_printed("1.32e8"), Some((1.32e8, 1e6)));
        let (v, u) = parse_printed("127.16").unwrap();
        assert_eq!(v, 127.16);
        assert!((u - 0.01).abs() < 1e-15);
        assert_eq!(parse_printed("21"), Some((21.0, 1.0)));
        assert_eq!(parse_printed("x"), None);
    }

    #[test]
    fn cell_agreement() {
        assert_eq!(Cell::new("1.4e8", 1.408e8).agreement, Agreement::Rounded);
        assert_eq!(Cell::new("3.54e8", 3.548e8).agreement, Agreement::Truncated);
        assert_eq!(Cell::new("16.4e6", 16.8e6).agreement, Agreement::Disagrees);
        assert_eq!(Cell::new("21", 15.0).agreement, Agreement::Disagrees);
    }

    #[test]
    fn table_1_reproduces_three_significant_digits() {
        let t = table1();
        for row in &t.rows {
            assert!(row.n_t.agrees(), "{:?}", row);
            assert!(row.n_t.rel_diff.abs() < 0.006, "{:?}", row);
        }
        // FB-DIMM: 21504e6 * 0.033 / 2 = 3.54816e8, printed 3.54e8 (truncated).
        assert_eq!(t.rows[5].n_t.computed, 3.548_16e8);
        assert_eq!(t.rows[5].n_t.agreement, Agreement::Truncated);
        assert_eq!(t.rows[0].n_t.computed, 3.3e7);
    }

    #[test]
    fn table_2_reproduces_n_t_and_b_data() {
        let t = table2();
        let [human, aircraft] = [&t.objects[0], &t.objects[1]];
        assert!(human.n_t.rel_diff.abs() < 0.03 && human.n_t.agrees());
        assert!(aircraft.n_t.rel_diff.abs() < 0.03 && aircraft.n_t.agrees());
        // Chained from the printed N_t, B_data rounds to the printed 127.16 and 485.51.
        assert_eq!(human.b_data_mib_per_s_chained.agreement, Agreement::Rounded);
        assert_eq!(
            aircraft.b_data_mib_per_s_chained.agreement,
            Agreement::Rounded
        );
        // From our own N_t it is within 1 %.
        assert!(human.b_data_mib_per_s.rel_diff.abs() < 0.01);
        assert!(aircraft.b_data_mib_per_s.rel_diff.abs() < 0.01);
    }

    #[test]
    fn table_2_sierpinski_rows() {
        let t = table2();
        let levels: Vec<u32> = t
            .objects
            .iter()
            .flat_map(|o| o.rows.iter().map(|r| r.sierpinski_levels))
            .collect();
        assert_eq!(levels, [0, 1, 0, 0, 1, 0, 0]);
        let flagged: Vec<(&str, f64, u32)> = t
            .objects
            .iter()
            .flat_map(|o| o.rows.iter().map(move |r| (o.name, r, o)))
            .filter(|(_, r, _)| !r.n_t_max_chained.agrees())
            .map(|(n, r, _)| (n, r.d_m, r.n_sub))
            .collect();
        // Only the aircraft's 16.4e6 disagrees with 4 x 4.2e6 = 16.8e6.
        assert_eq!(flagged, [("aircraft", 20.0, 4)]);
        assert_eq!(t.objects[1].rows[1].n_t_max_chained.computed, 16.8e6);
    }

    #[test]
    fn table_2_sigma_model_and_implied_constant() {
        let t = table2();
        // W H (2 tan(1/2048))^2 = 786432 * 9.5367e-7 = 0.75000 per D^2.
        assert!((t.model_screen_area_per_d2 - 0.75).abs() < 1e-6);
        let human = &t.objects[0];
        // 0.45 m^2 / (0.75 * 4 m^2) = 15 %.
        assert!((human.rows[0].sigma_pct.computed - 15.0).abs() < 1e-4);
        // Four printed cells imply about 0.53 D^2; the human at 5 m implies 0.45.
        let implied: Vec<f64> = t
            .objects
            .iter()
            .flat_map(|o| o.rows.iter().map(|r| r.implied_screen_area_per_d2))
            .collect();
        for (i, c) in implied.iter().enumerate() {
            if i == 2 {
                assert!((c - 0.45).abs() < 1e-9, "{c}");
            } else {
                assert!((0.51..0.55).contains(c), "{i}: {c}");
            }
        }
    }

    #[test]
    fn about_100_objects_per_frame() {
        let t = table2();
        let fb = |o: &Table2Object| o.objects_per_bus[5].clone();
        assert_eq!(fb(&t.objects[0]).at_2_bytes, 325.0);
        assert_eq!(fb(&t.objects[1]).at_2_bytes, 83.0);
    }
}
