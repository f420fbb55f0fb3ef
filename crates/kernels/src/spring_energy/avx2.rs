//! The springs' potential energy in AVX2 intrinsics, four springs a register: each end's
//! position loaded as one `[x, y, z, _]` vector (one four-double load, short of the last
//! particle), the separations transposed to lanes, the
//! energies computed by the scalar operations in their order (no FMA), then added to the sum
//! one after the other in scene order: the bits of the plain loop.
use super::add_one_at_a_time;
use crate::simd::avx2::{differences, ends_of_four, squared_length, to_lanes};
use crate::SpringArrays;
use std::arch::x86_64::*;

/// The energies of springs `s..s + 4` at `x` (`n` particles).
///
/// # Safety
/// The CPU has AVX2.
#[inline(always)]
unsafe fn energies(a: &SpringArrays, s: usize, x: *const f64, n: usize) -> [f64; 4] {
    let e = ends_of_four(&a.i, &a.j, s, n);
    let (k, rest) = (&a.k[s..s + 4], &a.rest_length[s..s + 4]);
    let mut out = [0.0; 4];
    // SAFETY: every end is below `n` (`ends_of_four`), and `e.four` only when the fourth
    // doubles are in `x` too; `k`, `rest` and `out` hold four doubles each.
    unsafe {
        let d = differences(x, &e);
        let [dx, dy, dz] = to_lanes(d);
        let (k, rest) = (_mm256_loadu_pd(k.as_ptr()), _mm256_loadu_pd(rest.as_ptr()));
        let l2 = squared_length(dx, dy, dz);
        let e = _mm256_sub_pd(_mm256_sqrt_pd(l2), rest);
        let linear = _mm256_cmp_pd(rest, _mm256_setzero_pd(), _CMP_EQ_OQ);
        let energy = _mm256_mul_pd(
            _mm256_mul_pd(_mm256_set1_pd(0.5), k),
            _mm256_blendv_pd(_mm256_mul_pd(e, e), l2, linear),
        );
        _mm256_storeu_pd(out.as_mut_ptr(), energy);
    }
    out
}

/// `super::potential_energy` (its arguments, its bits).
///
/// # Safety
/// The CPU has AVX2.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn potential_energy(a: &SpringArrays, x: &[f64]) -> f64 {
    let n = x.len() / 3;
    let full = a.len() - a.len() % 4;
    let mut u = 0.0;
    for s in (0..full).step_by(4) {
        // SAFETY: the CPU has AVX2 (the caller's); `energies` checks its own bounds.
        let e = unsafe { energies(a, s, x.as_ptr(), n) };
        u += e[0];
        u += e[1];
        u += e[2];
        u += e[3];
    }
    add_one_at_a_time(a, full, x, u)
}
