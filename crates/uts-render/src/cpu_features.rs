//! Run-time CPU feature test shared by the renderer's SIMD passes
//! (`vertex_pass.rs`, `triangle_pass.rs`).

/// True when the CPU has every feature the passes' `run_avx512` functions
/// are compiled for: AVX-512 F, DQ, VL and BW. (The standard library caches
/// the detection, so this is a few loads per call.)
#[cfg(target_arch = "x86_64")]
#[inline]
pub(crate) fn has_avx512() -> bool {
    std::arch::is_x86_feature_detected!("avx512f")
        && std::arch::is_x86_feature_detected!("avx512dq")
        && std::arch::is_x86_feature_detected!("avx512vl")
        && std::arch::is_x86_feature_detected!("avx512bw")
}
