//! XPBD's independent-constraint loop in AVX2 intrinsics, four constraints a register: each
//! end's position loaded as one `[x, y, z, _]` vector, the differences taken in that form and
//! transposed to structure-of-arrays lanes, solved by the operations of `solve_one` in its
//! order (add, subtract, multiply, divide, square root: the IEEE operations of the scalar
//! loop, no FMA), then transposed back and stored three doubles an end. A group of four with
//! a coincident constraint runs `project_one` for its four instead, so the bits are those of
//! the scalar loop (`the_avx2_copy_gives_the_baseline_bits`).
use super::{StepCoefficients, XpbdConstraints, COINCIDENT};
use crate::shared::SharedPositions;
use crate::simd::avx2::{from_lanes, load3, store3, to_lanes};
use std::arch::x86_64::*;
use std::ops::Range;

/// Each lane of `v` in all four lanes.
#[inline(always)]
unsafe fn broadcast_lanes(v: __m256d) -> [__m256d; 4] {
    unsafe {
        [
            _mm256_permute4x64_pd(v, 0x00),
            _mm256_permute4x64_pd(v, 0x55),
            _mm256_permute4x64_pd(v, 0xAA),
            _mm256_permute4x64_pd(v, 0xFF),
        ]
    }
}

/// True when a lane of lengths `l` at rest lengths `rest` has coincident ends (the scalar
/// `skipped`: `l <= COINCIDENT rest` or `l == 0`).
#[inline(always)]
unsafe fn any_coincident(l: __m256d, rest: __m256d) -> bool {
    unsafe {
        let short = _mm256_cmp_pd(
            l,
            _mm256_mul_pd(_mm256_set1_pd(COINCIDENT), rest),
            _CMP_LE_OQ,
        );
        let zero = _mm256_cmp_pd(l, _mm256_setzero_pd(), _CMP_EQ_OQ);
        _mm256_movemask_pd(_mm256_or_pd(short, zero)) != 0
    }
}

impl XpbdConstraints {
    /// Constraints `range` (sharing no particle) four at a time, the remainder one at a time;
    /// `lambda` holds their multipliers from index 0.
    ///
    /// # Safety
    /// The CPU has AVX2; `check_lengths` held for `x`, `x_prev` and `lambda`; no other
    /// thread touches these constraints' particles meanwhile.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn project_quads(
        &self,
        range: Range<usize>,
        x: SharedPositions,
        x_prev: &[f64],
        lambda: &mut [f64],
        step: StepCoefficients,
    ) {
        let (xp, pp) = (x.ptr(), x_prev.as_ptr());
        let mut s = range.start;
        while s + 4 <= range.end {
            let q = s - range.start;
            let a: [usize; 4] = std::array::from_fn(|t| 3 * self.i[s + t] as usize);
            let b: [usize; 4] = std::array::from_fn(|t| 3 * self.j[s + t] as usize);
            // SAFETY: the caller's bounds (every end is below the particles `x` holds), and
            // the constraint arrays hold `s..s + 4`.
            unsafe {
                let xa = a.map(|a| load3(xp.add(a)));
                let xb = b.map(|b| load3(xp.add(b)));
                let d: [__m256d; 4] = std::array::from_fn(|t| _mm256_sub_pd(xa[t], xb[t]));
                let r: [__m256d; 4] = std::array::from_fn(|t| {
                    let moved_a = _mm256_sub_pd(xa[t], load3(pp.add(a[t])));
                    let moved_b = _mm256_sub_pd(xb[t], load3(pp.add(b[t])));
                    _mm256_sub_pd(moved_a, moved_b)
                });
                let [dx, dy, dz] = to_lanes(d);
                let [rx, ry, rz] = to_lanes(r);
                let sq = |v| _mm256_mul_pd(v, v);
                let l = _mm256_sqrt_pd(_mm256_add_pd(_mm256_add_pd(sq(dx), sq(dy)), sq(dz)));
                let inv_l = _mm256_div_pd(_mm256_set1_pd(1.0), l);
                let [nx, ny, nz] = [dx, dy, dz].map(|d| _mm256_mul_pd(d, inv_l));
                let mut motion = _mm256_add_pd(_mm256_setzero_pd(), _mm256_mul_pd(nx, rx));
                motion = _mm256_add_pd(motion, _mm256_mul_pd(ny, ry));
                motion = _mm256_add_pd(motion, _mm256_mul_pd(nz, rz));
                let load = |v: &[f64]| _mm256_loadu_pd(v.as_ptr().add(s));
                let rest = load(&self.rest_length);
                let alpha = _mm256_mul_pd(load(&self.inv_k), _mm256_set1_pd(step.inv_h2));
                let gamma = _mm256_mul_pd(load(&self.c_over_k), _mm256_set1_pd(step.inv_h));
                if any_coincident(l, rest) {
                    for t in 0..4 {
                        self.project_one(s + t, x, x_prev, &mut lambda[q + t], step);
                    }
                    s += 4;
                    continue;
                }
                let lam = _mm256_loadu_pd(lambda.as_ptr().add(q));
                let mut num = _mm256_add_pd(_mm256_sub_pd(l, rest), _mm256_mul_pd(alpha, lam));
                num = _mm256_add_pd(num, _mm256_mul_pd(gamma, motion));
                let one_plus_gamma = _mm256_add_pd(_mm256_set1_pd(1.0), gamma);
                let den = _mm256_add_pd(_mm256_mul_pd(one_plus_gamma, load(&self.w_sum)), alpha);
                // -(num) / den: the sign flipped, as the scalar negation.
                let dlambda = _mm256_div_pd(_mm256_xor_pd(num, _mm256_set1_pd(-0.0)), den);
                _mm256_storeu_pd(lambda.as_mut_ptr().add(q), _mm256_add_pd(lam, dlambda));
                let si = broadcast_lanes(_mm256_mul_pd(load(&self.w_i), dlambda));
                let sj = broadcast_lanes(_mm256_mul_pd(load(&self.w_j), dlambda));
                let n = from_lanes(nx, ny, nz);
                for t in 0..4 {
                    store3(
                        xp.add(a[t]),
                        _mm256_add_pd(xa[t], _mm256_mul_pd(si[t], n[t])),
                    );
                    store3(
                        xp.add(b[t]),
                        _mm256_sub_pd(xb[t], _mm256_mul_pd(sj[t], n[t])),
                    );
                }
            }
            s += 4;
        }
        for s in s..range.end {
            self.project_one(s, x, x_prev, &mut lambda[s - range.start], step);
        }
    }
}
