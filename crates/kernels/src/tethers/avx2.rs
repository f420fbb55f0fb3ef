//! The tether pass's independent loop in AVX2 intrinsics, four tethers a register: each free
//! particle's and its pin's position loaded as one `[x, y, z, _]` vector, the separations
//! transposed to lanes, the length and the scale `D / l` by `project_chunk`'s operations in
//! its order (no FMA), the projected or the unchanged position chosen by a select, transposed
//! back and stored three doubles a particle. So the bits are those of the portable loop
//! (`the_avx2_copy_gives_the_baseline_bits`).
use super::Tethers;
use crate::shared::SharedPositions;
use crate::simd::avx2::{from_lanes, load3_each, squared_length, store3, sub_each, to_lanes};
use std::arch::x86_64::*;
use std::ops::Range;

/// One coordinate of four tethers: `pin + scale d` where `taut`, else `unchanged`.
#[inline(always)]
unsafe fn pick(
    taut: __m256d,
    pin: __m256d,
    scale: __m256d,
    d: __m256d,
    unchanged: __m256d,
) -> __m256d {
    unsafe {
        let projected = _mm256_add_pd(pin, _mm256_mul_pd(scale, d));
        _mm256_blendv_pd(unchanged, projected, taut)
    }
}

impl Tethers {
    /// The tethers `base + f`, `f` in `range` (distinct free particles), four at a time, the
    /// remainder one at a time.
    ///
    /// # Safety
    /// The CPU has AVX2; every index is below the particles `x` holds (asserted in
    /// `project`); no other thread writes these free particles meanwhile.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn project_quads_avx2(
        &self,
        base: usize,
        range: Range<usize>,
        x: SharedPositions,
    ) {
        let xp = x.ptr();
        let mut f = range.start;
        while f + 4 <= range.end {
            let (free, pin) = (&self.free[f..f + 4], &self.pin[base + f..base + f + 4]);
            let end = |p: u32| 3 * p as usize;
            let a = [end(free[0]), end(free[1]), end(free[2]), end(free[3])];
            let p = [end(pin[0]), end(pin[1]), end(pin[2]), end(pin[3])];
            // SAFETY: the caller's bounds; the tether arrays hold `f..f + 4`. Straight-line
            // code: a closure over vectors here would be a function of its own without AVX2.
            unsafe {
                let (xi, xpin) = (load3_each(xp, a), load3_each(xp, p));
                let [dx, dy, dz] = to_lanes(sub_each(xi, xpin));
                let [ix, iy, iz] = to_lanes(xi);
                let [px, py, pz] = to_lanes(xpin);
                let l2 = squared_length(dx, dy, dz);
                let l = _mm256_sqrt_pd(l2);
                let rest = _mm256_loadu_pd(self.rest_length.as_ptr().add(base + f));
                let scale = _mm256_div_pd(rest, l);
                let taut = _mm256_cmp_pd(l, rest, _CMP_GT_OQ);
                let out = from_lanes(
                    pick(taut, px, scale, dx, ix),
                    pick(taut, py, scale, dy, iy),
                    pick(taut, pz, scale, dz, iz),
                );
                store3(xp.add(a[0]), out[0]);
                store3(xp.add(a[1]), out[1]);
                store3(xp.add(a[2]), out[2]);
                store3(xp.add(a[3]), out[3]);
            }
            f += 4;
        }
        for f in f..range.end {
            self.project_one(base, f, x);
        }
    }
}
