//! The damped spring force's lane scatter in AVX2 intrinsics, four springs a register: each
//! end's position and velocity loaded as one `[x, y, z, _]` vector (one four-double load,
//! short of the last particle), the differences taken in
//! that form and transposed to structure-of-arrays lanes, `damped_terms` computed by its
//! operations in its order (add, subtract, multiply, divide, square root and selects: the IEEE
//! operations of the scalar code, no FMA), the forces transposed back and added to both ends
//! spring after spring, in scene order. So the bits are those of the scalar loop
//! (`the_avx2_scatter_gives_the_baseline_bits`).
use super::{scatter_one_at_a_time, COINCIDENT};
use crate::simd::avx2::{add3, differences, ends_of_four, from_lanes, squared_length, to_lanes};
use crate::SpringArrays;
use std::arch::x86_64::*;

/// `damped_terms` of four springs in lanes: separations `d`, relative velocities `vr`
/// (`[x, y, z]` lanes), stiffness, rest length and damping. Returns each spring's factor `s`
/// of `f_i = s d`, its energy and its damping power.
#[inline(always)]
unsafe fn damped_terms_lanes(
    [dx, dy, dz]: [__m256d; 3],
    [vx, vy, vz]: [__m256d; 3],
    k: __m256d,
    rest: __m256d,
    c: __m256d,
) -> [__m256d; 3] {
    unsafe {
        let zero = _mm256_setzero_pd();
        let sign = _mm256_set1_pd(-0.0);
        let l2 = squared_length(dx, dy, dz);
        let l = _mm256_sqrt_pd(l2);
        let inv = _mm256_div_pd(_mm256_set1_pd(1.0), l);
        let inv = _mm256_blendv_pd(inv, zero, _mm256_cmp_pd(l, zero, _CMP_EQ_OQ));
        let e = _mm256_sub_pd(l, rest);
        let linear = _mm256_cmp_pd(rest, zero, _CMP_EQ_OQ);
        let energy = _mm256_mul_pd(
            _mm256_mul_pd(_mm256_set1_pd(0.5), k),
            _mm256_blendv_pd(_mm256_mul_pd(e, e), l2, linear),
        );
        let neg_k = _mm256_xor_pd(k, sign);
        let stretched = _mm256_mul_pd(_mm256_mul_pd(neg_k, e), inv);
        let short = _mm256_cmp_pd(
            l,
            _mm256_mul_pd(_mm256_set1_pd(COINCIDENT), rest),
            _CMP_LE_OQ,
        );
        let stiff = _mm256_blendv_pd(_mm256_blendv_pd(stretched, zero, short), neg_k, linear);
        let along = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(vx, dx), _mm256_mul_pd(vy, dy)),
            _mm256_mul_pd(vz, dz),
        );
        let speed = _mm256_mul_pd(along, inv);
        let cs = _mm256_mul_pd(c, speed);
        let scale = _mm256_sub_pd(stiff, _mm256_mul_pd(cs, inv));
        [scale, energy, _mm256_xor_pd(_mm256_mul_pd(cs, speed), sign)]
    }
}

/// Four springs' forces on their first ends (`[x, y, z, _]` each), energies and damping
/// powers, and their ends.
struct Group {
    ends: [[usize; 4]; 2],
    fs: [__m256d; 4],
    energy: __m256d,
    power: __m256d,
}

/// Springs `s..s + 4`: their [`Group`] at `x`, `v` (`n` particles each).
///
/// # Safety
/// The CPU has AVX2.
#[inline(always)]
unsafe fn group(a: &SpringArrays, s: usize, x: *const f64, v: *const f64, n: usize) -> Group {
    let e = ends_of_four(&a.i, &a.j, s, n);
    // The fields are public, so each is sliced (and its length checked) on its own.
    let (k, rest, c) = (&a.k[s..s + 4], &a.rest_length[s..s + 4], &a.c[s..s + 4]);
    // SAFETY: every end is below `n` (`ends_of_four`), and `e.four` only when the fourth
    // doubles are in `x` and `v` too; `k`, `rest` and `c` hold four doubles each.
    unsafe {
        let (d, vr) = (differences(x, &e), differences(v, &e));
        let (d, vr) = (to_lanes(d), to_lanes(vr));
        let [scale, energy, power] = damped_terms_lanes(
            d,
            vr,
            _mm256_loadu_pd(k.as_ptr()),
            _mm256_loadu_pd(rest.as_ptr()),
            _mm256_loadu_pd(c.as_ptr()),
        );
        let fs = from_lanes(
            _mm256_mul_pd(d[0], scale),
            _mm256_mul_pd(d[1], scale),
            _mm256_mul_pd(d[2], scale),
        );
        Group {
            ends: [e.i, e.j],
            fs,
            energy,
            power,
        }
    }
}

/// Group `g` of springs `s..s + 4` added to both ends, spring after spring (an end only when
/// `owns` it, at `f[3 (p - base)..]`), and with `LEDGER` each spring's energy and power handed
/// to `each` in scene order.
///
/// # Safety
/// The CPU has AVX2.
#[inline(always)]
unsafe fn add_group<const LEDGER: bool>(
    s: usize,
    g: Group,
    (f, base): (&mut [f64], usize),
    owns: &impl Fn(usize) -> bool,
    each: &mut impl FnMut(usize, f64, f64),
) {
    let (mut e, mut p) = ([0.0; 4], [0.0; 4]);
    // SAFETY: the CPU has AVX2 (the caller's); `e` and `p` hold four doubles.
    unsafe {
        if LEDGER {
            _mm256_storeu_pd(e.as_mut_ptr(), g.energy);
            _mm256_storeu_pd(p.as_mut_ptr(), g.power);
        }
        for t in 0..4 {
            if owns(g.ends[0][t]) {
                add3(f, 3 * (g.ends[0][t] - base), g.fs[t]);
            }
            if owns(g.ends[1][t]) {
                // `+= -f_s` at the second end, as the scatter loop negates it.
                let minus = _mm256_xor_pd(g.fs[t], _mm256_set1_pd(-0.0));
                add3(f, 3 * (g.ends[1][t] - base), minus);
            }
            if LEDGER {
                each(s + t, e[t], p[t]);
            }
        }
    }
}

/// The lane scatter of `super::scatter_lanes` (its arguments, its bits). Each group of four
/// springs is computed before the previous one is added to `f` (its loads read `x` and `v`
/// only); the adds stay in scene order.
///
/// # Safety
/// The CPU has AVX2.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn scatter_lanes<const LEDGER: bool>(
    a: &SpringArrays,
    x: &[f64],
    v: &[f64],
    (f, base): (&mut [f64], usize),
    owns: impl Fn(usize) -> bool,
    mut each: impl FnMut(usize, f64, f64),
) {
    let n = x.len().min(v.len()) / 3;
    let full = a.len() - a.len() % 4;
    let (xp, vp) = (x.as_ptr(), v.as_ptr());
    if full > 0 {
        // SAFETY: the CPU has AVX2 (the caller's); `group` checks its own bounds.
        unsafe {
            let mut pending = group(a, 0, xp, vp, n);
            for s in (4..full).step_by(4) {
                let next = group(a, s, xp, vp, n);
                add_group::<LEDGER>(s - 4, pending, (&mut *f, base), &owns, &mut each);
                pending = next;
            }
            add_group::<LEDGER>(full - 4, pending, (&mut *f, base), &owns, &mut each);
        }
    }
    scatter_one_at_a_time::<LEDGER>(a, full, x, v, (f, base), &owns, &mut each);
}
