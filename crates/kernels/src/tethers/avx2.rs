//! The tether pass in AVX2 intrinsics, four free particles a register: their positions
//! loaded once as `[x, y, z, _]` vectors and transposed to lanes, then for each slot their
//! pins' positions, the separations, the length and the scale `D / l` by `project_chunk`'s
//! operations in its order (no FMA) and the projected or the unchanged position chosen by a
//! select, kept in registers from slot to slot, transposed back and stored three doubles a
//! particle at the end. So the bits are those of the portable slot-by-slot loop
//! (`the_avx2_copy_gives_the_baseline_bits`).
use super::Tethers;
use crate::shared::SharedPositions;
use crate::simd::avx2::{from_lanes, load3_each, squared_length, store3, to_lanes};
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
    /// The free particles `range` (distinct), four at a time: each quad's positions loaded
    /// once, its tethers applied slot after slot in registers (each particle's in order), then
    /// stored once; the remainder one tether at a time. Each particle sees the operations of
    /// the slot-by-slot pass in the same order, so the same bits.
    ///
    /// # Safety
    /// The CPU has AVX2; every index is below the particles `x` holds (asserted in
    /// `project`); no other thread writes these free particles meanwhile.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn project_particles_avx2(&self, range: Range<usize>, x: SharedPositions) {
        let xp = x.ptr();
        let per_slot = self.free.len();
        let end = |p: u32| 3 * p as usize;
        let mut f = range.start;
        while f + 4 <= range.end {
            let free = &self.free[f..f + 4];
            let a = [end(free[0]), end(free[1]), end(free[2]), end(free[3])];
            // SAFETY: the caller's bounds; the tether arrays hold `f..f + 4` in every slot.
            // Straight-line code: a closure over vectors here would be a function of its own
            // without AVX2.
            unsafe {
                let [mut ix, mut iy, mut iz] = to_lanes(load3_each(xp, a));
                for k in 0..self.slots {
                    let at = k * per_slot + f;
                    let pin = &self.pin[at..at + 4];
                    let p = [end(pin[0]), end(pin[1]), end(pin[2]), end(pin[3])];
                    let [px, py, pz] = to_lanes(load3_each(xp, p));
                    let (dx, dy, dz) = (
                        _mm256_sub_pd(ix, px),
                        _mm256_sub_pd(iy, py),
                        _mm256_sub_pd(iz, pz),
                    );
                    let l = _mm256_sqrt_pd(squared_length(dx, dy, dz));
                    let rest = _mm256_loadu_pd(self.rest_length.as_ptr().add(at));
                    let scale = _mm256_div_pd(rest, l);
                    let taut = _mm256_cmp_pd(l, rest, _CMP_GT_OQ);
                    ix = pick(taut, px, scale, dx, ix);
                    iy = pick(taut, py, scale, dy, iy);
                    iz = pick(taut, pz, scale, dz, iz);
                }
                let out = from_lanes(ix, iy, iz);
                for (t, &at) in a.iter().enumerate() {
                    store3(xp.add(at), out[t]);
                }
            }
            f += 4;
        }
        for f in f..range.end {
            for k in 0..self.slots {
                self.project_one(k * per_slot, f, x);
            }
        }
    }
}
