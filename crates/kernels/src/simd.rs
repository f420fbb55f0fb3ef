//! Each kernel's lane loop in two forms, chosen at run time: the portable loop for the baseline
//! x86-64 the build targets (SSE2, two `f64` a register), and AVX2 intrinsics (four; the
//! `avx2.rs` beside each kernel). Only add, subtract, multiply, divide, square root and selects
//! run in lanes, which AVX2 computes with the same IEEE rounding as SSE2 (no FMA is used), so
//! the two give the same bits.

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

/// Moving `[x, y, z]` triples in and out of AVX2 registers, shared by the kernels' intrinsics.
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2 {
    use std::arch::x86_64::*;

    /// `[p[0], p[1], p[2], 0]`, reading three doubles.
    #[inline(always)]
    pub(crate) unsafe fn load3(p: *const f64) -> __m256d {
        unsafe {
            let low = _mm_loadu_pd(p);
            _mm256_insertf128_pd(_mm256_castpd128_pd256(low), _mm_load_sd(p.add(2)), 1)
        }
    }

    /// The triples at `p + at[0]`, ..., `p + at[3]` (offsets in doubles), as [`load3`] reads
    /// each. Written out: an `array::map` here would be a function of its own without AVX2.
    #[inline(always)]
    pub(crate) unsafe fn load3_each(p: *const f64, at: [usize; 4]) -> [__m256d; 4] {
        unsafe {
            [
                load3(p.add(at[0])),
                load3(p.add(at[1])),
                load3(p.add(at[2])),
                load3(p.add(at[3])),
            ]
        }
    }

    /// `[p[0], p[1], p[2], p[3]]` at `p + at[0]`, ..., `p + at[3]` (offsets in doubles): the
    /// triples of [`load3_each`] with the next double in the fourth lane, one load each (no
    /// insert). For a triple that is not the last of its array.
    #[inline(always)]
    pub(crate) unsafe fn load4_each(p: *const f64, at: [usize; 4]) -> [__m256d; 4] {
        unsafe {
            [
                _mm256_loadu_pd(p.add(at[0])),
                _mm256_loadu_pd(p.add(at[1])),
                _mm256_loadu_pd(p.add(at[2])),
                _mm256_loadu_pd(p.add(at[3])),
            ]
        }
    }

    /// [`load4_each`] where `four` (no triple is the last of its array), else [`load3_each`].
    #[inline(always)]
    pub(crate) unsafe fn load_each(p: *const f64, at: [usize; 4], four: bool) -> [__m256d; 4] {
        unsafe {
            if four {
                load4_each(p, at)
            } else {
                load3_each(p, at)
            }
        }
    }

    /// The ends of four springs in flat `3n` arrays: the offset of each end's first double,
    /// and whether four-double loads may read them all (no end is the last particle).
    pub(crate) struct Ends {
        pub(crate) i3: [usize; 4],
        pub(crate) j3: [usize; 4],
        pub(crate) four: bool,
    }

    /// The [`Ends`] of springs `s..s + 4` (`first[s]`-`second[s]`, ...) over `n` particles.
    ///
    /// # Panics
    /// If `s + 4` passes either array, or an end is not below `n`.
    #[inline(always)]
    pub(crate) fn ends_of_four(first: &[u32], second: &[u32], s: usize, n: usize) -> Ends {
        let (si, sj) = (&first[s..s + 4], &second[s..s + 4]);
        let i = [
            si[0] as usize,
            si[1] as usize,
            si[2] as usize,
            si[3] as usize,
        ];
        let j = [
            sj[0] as usize,
            sj[1] as usize,
            sj[2] as usize,
            sj[3] as usize,
        ];
        let top = (i[0].max(i[1]).max(i[2]).max(i[3])).max(j[0].max(j[1]).max(j[2]).max(j[3]));
        if top >= n {
            springs_out_of_range(s, n);
        }
        Ends {
            i3: [3 * i[0], 3 * i[1], 3 * i[2], 3 * i[3]],
            j3: [3 * j[0], 3 * j[1], 3 * j[2], 3 * j[3]],
            four: top + 1 < n,
        }
    }

    /// `p_i - p_j` for the four springs of `e` (`[x, y, z, _]` each), `p` holding the `n`
    /// particles `e` was made for ([`load_each`]).
    #[inline(always)]
    pub(crate) unsafe fn differences(p: *const f64, e: &Ends) -> [__m256d; 4] {
        unsafe { sub_each(load_each(p, e.i3, e.four), load_each(p, e.j3, e.four)) }
    }

    /// `a[t] - b[t]` for each of four vectors.
    #[inline(always)]
    pub(crate) unsafe fn sub_each(a: [__m256d; 4], b: [__m256d; 4]) -> [__m256d; 4] {
        unsafe {
            [
                _mm256_sub_pd(a[0], b[0]),
                _mm256_sub_pd(a[1], b[1]),
                _mm256_sub_pd(a[2], b[2]),
                _mm256_sub_pd(a[3], b[3]),
            ]
        }
    }

    /// `(x x + y y) + z z` per lane, in the scalar loops' order.
    #[inline(always)]
    pub(crate) unsafe fn squared_length(x: __m256d, y: __m256d, z: __m256d) -> __m256d {
        unsafe {
            _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(x, x), _mm256_mul_pd(y, y)),
                _mm256_mul_pd(z, z),
            )
        }
    }

    /// `p[0..3] = v[0..3]`, writing three doubles.
    #[inline(always)]
    pub(crate) unsafe fn store3(p: *mut f64, v: __m256d) {
        unsafe {
            _mm_storeu_pd(p, _mm256_castpd256_pd128(v));
            _mm_store_sd(p.add(2), _mm256_extractf128_pd(v, 1));
        }
    }

    /// `f[at..at + 3] += add`, the slice bounds checked (a spring pass's add to one end).
    #[inline(always)]
    pub(crate) unsafe fn add3(f: &mut [f64], at: usize, add: __m256d) {
        let fp = &mut f[at..at + 3];
        // SAFETY: `fp` holds three doubles.
        unsafe { store3(fp.as_mut_ptr(), _mm256_add_pd(load3(fp.as_ptr()), add)) }
    }

    /// The panic of a group of four springs from `s` with an end past the `n` particles of
    /// its arrays (kept out of the loops).
    #[cold]
    #[inline(never)]
    pub(crate) fn springs_out_of_range(s: usize, n: usize) -> ! {
        panic!(
            "springs {s}..{} end below the {n} particles of the arrays",
            s + 4
        )
    }

    /// Four `[x, y, z, _]` vectors as `[x0..x3]`, `[y0..y3]`, `[z0..z3]`.
    #[inline(always)]
    pub(crate) unsafe fn to_lanes(v: [__m256d; 4]) -> [__m256d; 3] {
        unsafe {
            let xz01 = _mm256_unpacklo_pd(v[0], v[1]);
            let y01 = _mm256_unpackhi_pd(v[0], v[1]);
            let xz23 = _mm256_unpacklo_pd(v[2], v[3]);
            let y23 = _mm256_unpackhi_pd(v[2], v[3]);
            [
                _mm256_permute2f128_pd(xz01, xz23, 0x20),
                _mm256_permute2f128_pd(y01, y23, 0x20),
                _mm256_permute2f128_pd(xz01, xz23, 0x31),
            ]
        }
    }

    /// Lanes `[x0..x3]`, `[y0..y3]`, `[z0..z3]` as four `[x, y, z, 0]` vectors.
    #[inline(always)]
    pub(crate) unsafe fn from_lanes(x: __m256d, y: __m256d, z: __m256d) -> [__m256d; 4] {
        unsafe {
            let xy02 = _mm256_unpacklo_pd(x, y);
            let xy13 = _mm256_unpackhi_pd(x, y);
            let zero = _mm256_setzero_pd();
            let zz02 = _mm256_unpacklo_pd(z, zero);
            let zz13 = _mm256_unpackhi_pd(z, zero);
            [
                _mm256_permute2f128_pd(xy02, zz02, 0x20),
                _mm256_permute2f128_pd(xy13, zz13, 0x20),
                _mm256_permute2f128_pd(xy02, zz02, 0x31),
                _mm256_permute2f128_pd(xy13, zz13, 0x31),
            ]
        }
    }
}

/// The bits of each value, for the tests that compare the two copies.
#[cfg(test)]
pub(crate) fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|v| v.to_bits()).collect()
}
