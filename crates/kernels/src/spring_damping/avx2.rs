//! The springs' damping forces in AVX2 intrinsics, four springs a register: each end's
//! position and velocity loaded as one `[x, y, z, _]` vector (one four-double load short of
//! the last particle), transposed to lanes, `((-c (vr . d / l)) / l)` by the scalar
//! operations in their order (no FMA), the forces transposed back and added to both ends
//! spring after spring in scene order, a spring without damper or with coincident ends
//! skipped: the bits of the plain loop.
use super::add_from;
use crate::simd::avx2::{add3, differences, ends_of_four, from_lanes, squared_length, to_lanes};
use crate::SpringArrays;
use std::arch::x86_64::*;

/// `super::add_damping_forces` (its arguments, its bits).
///
/// # Safety
/// The CPU has AVX2.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn add_damping_forces(a: &SpringArrays, x: &[f64], v: &[f64], f: &mut [f64]) {
    let n = x.len().min(v.len()).min(f.len()) / 3;
    let full = a.len() - a.len() % 4;
    let (xp, vp) = (x.as_ptr(), v.as_ptr());
    for s in (0..full).step_by(4) {
        let e = ends_of_four(&a.i, &a.j, s, n);
        let c = &a.c[s..s + 4];
        // SAFETY: the CPU has AVX2 (the caller's); every end is below `n` (`ends_of_four`), so
        // its three doubles are in `x`, `v` and `f`, and `e.four` only when the fourth are in
        // `x` and `v` too; `c` holds four doubles.
        unsafe {
            let (d, vr) = (differences(xp, &e), differences(vp, &e));
            let [dx, dy, dz] = to_lanes(d);
            let [vx, vy, vz] = to_lanes(vr);
            let c = _mm256_loadu_pd(c.as_ptr());
            let l = _mm256_sqrt_pd(squared_length(dx, dy, dz));
            let zero = _mm256_setzero_pd();
            let skip = _mm256_or_pd(
                _mm256_cmp_pd(c, zero, _CMP_EQ_OQ),
                _mm256_cmp_pd(l, zero, _CMP_EQ_OQ),
            );
            let skip = _mm256_movemask_pd(skip);
            let along = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(vx, dx), _mm256_mul_pd(vy, dy)),
                _mm256_mul_pd(vz, dz),
            );
            let minus = _mm256_set1_pd(-0.0);
            let neg_c = _mm256_xor_pd(c, minus);
            let scale = _mm256_div_pd(_mm256_mul_pd(neg_c, _mm256_div_pd(along, l)), l);
            let fs = from_lanes(
                _mm256_mul_pd(dx, scale),
                _mm256_mul_pd(dy, scale),
                _mm256_mul_pd(dz, scale),
            );
            for (t, fs) in fs.into_iter().enumerate() {
                if skip & (1 << t) == 0 {
                    add3(f, e.i3[t], fs);
                    // `+= -f_s` at the second end, as the plain loop negates it.
                    add3(f, e.j3[t], _mm256_xor_pd(fs, minus));
                }
            }
        }
    }
    add_from(a, full, x, v, f);
}
