//! The data buses of the article's Table 1 (its reference 22) and the
//! megabyte conventions used by Tables 1 and 2.
//!
//! Table 1 gives bandwidths in "MB/s" and its `N_t` column follows from
//! `MB = 10^6 B` (see [`crate::tables`]); Table 2's `B_data` column is in
//! MiB/s (`2^20 B`). Both constants are here so that every caller says which
//! one it means.

use serde::Serialize;

/// Bytes in a decimal megabyte (10^6), Table 1's "MB".
pub const MB_BYTES: f64 = 1e6;

/// Bytes in a binary mebibyte (2^20), Table 2's "MB".
pub const MIB_BYTES: f64 = 1_048_576.0;

/// A data bus between the memory holding the surfaces and the renderer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Bus {
    /// Name as the article prints it (with the obvious typo "DDR553" read as
    /// DDR 533, whose dual-channel rate 8533 MB/s the table gives).
    pub name: &'static str,
    /// Peak bandwidth, bytes per second (Table 1's MB/s times 10^6).
    pub bytes_per_s: f64,
}

impl Bus {
    /// Peak bandwidth in decimal MB/s, as Table 1 prints it.
    pub fn mb_per_s(&self) -> f64 {
        self.bytes_per_s / MB_BYTES
    }
}

/// The six buses of Table 1, in the article's order.
pub const TABLE1_BUSES: [Bus; 6] = [
    Bus {
        name: "AGP 8x",
        bytes_per_s: 2000e6,
    },
    Bus {
        name: "PCI Express x16",
        bytes_per_s: 4000e6,
    },
    Bus {
        name: "PCI Express x32",
        bytes_per_s: 8000e6,
    },
    Bus {
        name: "DDR 533 dual channel",
        bytes_per_s: 8533e6,
    },
    Bus {
        name: "DDR2 800 dual channel",
        bytes_per_s: 12800e6,
    },
    Bus {
        name: "FB-DIMM 566/667",
        bytes_per_s: 21504e6,
    },
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_1_bandwidths() {
        let mb: Vec<f64> = TABLE1_BUSES.iter().map(Bus::mb_per_s).collect();
        assert_eq!(mb, [2000.0, 4000.0, 8000.0, 8533.0, 12800.0, 21504.0]);
        assert_eq!(MIB_BYTES, 2f64.powi(20));
    }
}
