//! Run-time CPU feature tests shared by the renderer's SIMD code
//! (`vertex_pass.rs`, `triangle_pass.rs`, `paper.rs`).

use std::sync::atomic::{AtomicBool, Ordering};

/// Set: the SIMD code answers "no AVX-512" whatever the CPU (see
/// [`force_portable`]).
static PORTABLE: AtomicBool = AtomicBool::new(false);

/// Makes the renderer take its portable (generic) code paths from now on
/// (`true`) or the fastest the CPU runs again (`false`), process-wide: for
/// tests of the portable paths on a CPU with AVX-512, and for measuring
/// them. Both give the same frames, so a concurrent frame is unaffected
/// but for speed.
pub fn force_portable(on: bool) {
    PORTABLE.store(on, Ordering::Relaxed);
}

/// True when the CPU has every feature the passes' `run_avx512` functions
/// are compiled for: AVX-512 F, DQ, VL and BW, unless [`force_portable`] is
/// set. (The standard library caches the detection, so this is a few loads
/// per call.)
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn has_avx512() -> bool {
    !PORTABLE.load(Ordering::Relaxed)
        && std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512dq")
        && std::arch::is_x86_feature_detected!("avx512vl")
        && std::arch::is_x86_feature_detected!("avx512bw")
}

/// [`has_avx512`] and BMI1, BMI2, LZCNT and POPCNT (the paper kernel's
/// scalar parts, paper.rs).
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn has_avx512_bmi() -> bool {
    has_avx512()
        && std::arch::is_x86_feature_detected!("bmi1")
        && std::arch::is_x86_feature_detected!("bmi2")
        && std::arch::is_x86_feature_detected!("lzcnt")
        && std::arch::is_x86_feature_detected!("popcnt")
}

/// [`has_avx512`] and AVX-512 CD (vector leading-zero counts: the depth
/// keys of triangle_pass.rs's strip pass).
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn has_avx512_cd() -> bool {
    has_avx512() && std::arch::is_x86_feature_detected!("avx512cd")
}
