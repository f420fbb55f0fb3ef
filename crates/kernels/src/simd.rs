//! The kernels' lane loops compiled twice: for the baseline x86-64 the build targets (SSE2, two
//! `f64` a register) and for AVX2 (four), chosen at run time. Only add, multiply, divide and
//! square root run in lanes, which AVX2 computes with the same IEEE rounding as SSE2 (no FMA
//! is enabled), so the two give the same bits.

/// True when the kernels may run their AVX2 copies (checked once, then a cached load).
#[inline(always)]
pub(crate) fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The bits of each value, for the tests that compare the two copies.
#[cfg(test)]
pub(crate) fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}
