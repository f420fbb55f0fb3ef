//! XPBD's independent-constraint loop in AVX2 intrinsics, four constraints a register: each
//! end's position loaded as one `[x, y, z, _]` vector, the differences taken in that form and
//! transposed to structure-of-arrays lanes, solved by the operations of `solve_one` in its
//! order (add, subtract, multiply, divide, square root: the IEEE operations of the scalar
//! loop, no FMA), then transposed back and stored three doubles an end. A group of four with
//! a coincident constraint runs `project_one` for its four instead, so the bits are those of
//! the scalar loop (`the_avx2_copy_gives_the_baseline_bits`).
use super::{StepCoefficients, XpbdConstraints, COINCIDENT};
use crate::shared::SharedPositions;
use crate::simd::avx2::{
    ends_of_four, from_lanes, load3_each, load_each, squared_length, store3, sub_each, to_lanes,
};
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

/// Four constraints' ends (offsets of their first doubles), positions, separations
/// `x_a - x_b` and motions apart since the step's start (`[x, y, z, _]` each).
struct Quad {
    a: [usize; 4],
    b: [usize; 4],
    xa: [__m256d; 4],
    xb: [__m256d; 4],
    d: [__m256d; 4],
    r: [__m256d; 4],
}

impl XpbdConstraints {
    /// Constraints `s..s + 4`: their [`Quad`] read from `x` and the start positions `p`.
    /// Straight-line code: a closure or `array::map` over vectors here would be a function of
    /// its own without AVX2, called per lane.
    ///
    /// # Safety
    /// The CPU has AVX2; the constraint arrays hold `s..s + 4` and every end is below the
    /// particles `x` and `p` hold; `p` holds `p_len` doubles.
    #[inline(always)]
    unsafe fn load_quad(&self, s: usize, x: *const f64, (p, p_len): (*const f64, usize)) -> Quad {
        let e = ends_of_four(&self.i, &self.j, s, p_len / 3);
        let (a, b) = (e.i3, e.j3);
        // SAFETY: the caller's bounds; four doubles of `p` where `e.four`.
        unsafe {
            let (xa, xb) = (load3_each(x, a), load3_each(x, b));
            let d = sub_each(xa, xb);
            // The start positions in one load each short of the last particle (`p` is read
            // only; `x`, which other threads write beside, is read three doubles an end).
            let (pa, pb) = (load_each(p, a, e.four), load_each(p, b, e.four));
            // How far the ends moved apart since the step's start: `(x_a - p_a) - (x_b - p_b)`.
            let r = sub_each(sub_each(xa, pa), sub_each(xb, pb));
            Quad { a, b, xa, xb, d, r }
        }
    }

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
            // SAFETY: the caller's bounds (every end is below the particles `x` holds), and
            // the constraint arrays hold `s..s + 4`.
            unsafe {
                let Quad { a, b, xa, xb, d, r } = self.load_quad(s, xp, (pp, x_prev.len()));
                let [dx, dy, dz] = to_lanes(d);
                let [rx, ry, rz] = to_lanes(r);
                let l2 = squared_length(dx, dy, dz);
                let l = _mm256_sqrt_pd(l2);
                let inv_l = _mm256_div_pd(_mm256_set1_pd(1.0), l);
                let (nx, ny, nz) = (
                    _mm256_mul_pd(dx, inv_l),
                    _mm256_mul_pd(dy, inv_l),
                    _mm256_mul_pd(dz, inv_l),
                );
                let mut motion = _mm256_add_pd(_mm256_setzero_pd(), _mm256_mul_pd(nx, rx));
                motion = _mm256_add_pd(motion, _mm256_mul_pd(ny, ry));
                motion = _mm256_add_pd(motion, _mm256_mul_pd(nz, rz));
                let rest = _mm256_loadu_pd(self.rest_length.as_ptr().add(s));
                let inv_k = _mm256_loadu_pd(self.inv_k.as_ptr().add(s));
                let c_over_k = _mm256_loadu_pd(self.c_over_k.as_ptr().add(s));
                let alpha = _mm256_mul_pd(inv_k, _mm256_set1_pd(step.inv_h2));
                let gamma = _mm256_mul_pd(c_over_k, _mm256_set1_pd(step.inv_h));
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
                let w_sum = _mm256_loadu_pd(self.w_sum.as_ptr().add(s));
                let den = _mm256_add_pd(_mm256_mul_pd(one_plus_gamma, w_sum), alpha);
                // -(num) / den: the sign flipped, as the scalar negation.
                let dlambda = _mm256_div_pd(_mm256_xor_pd(num, _mm256_set1_pd(-0.0)), den);
                _mm256_storeu_pd(lambda.as_mut_ptr().add(q), _mm256_add_pd(lam, dlambda));
                let w_i = _mm256_loadu_pd(self.w_i.as_ptr().add(s));
                let w_j = _mm256_loadu_pd(self.w_j.as_ptr().add(s));
                let si = broadcast_lanes(_mm256_mul_pd(w_i, dlambda));
                let sj = broadcast_lanes(_mm256_mul_pd(w_j, dlambda));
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
