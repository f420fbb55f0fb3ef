//! The damped spring force's lane scatter in AVX2 intrinsics, four springs a register, into
//! padded forces (`crate::padded`): each end's position and velocity loaded as one
//! `[x, y, z, _]` vector (one four-double load, short of the last particle), the differences
//! taken in that form and transposed to structure-of-arrays lanes, `damped_terms` computed by
//! its operations in its order (add, subtract, multiply, divide, square root and selects: the
//! IEEE operations of the scalar code, no FMA), the forces transposed back and added to both
//! ends' padded slots spring after spring, in scene order. So the bits are those of the scalar
//! loop (`the_avx2_scatter_gives_the_portable_bits`).
use super::COINCIDENT;
use crate::padded::{CheckedSprings, PaddedForce};
use crate::simd::avx2::{differences, from_lanes, squared_length, to_lanes, Ends};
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

/// Springs `s..s + 4` of `a` (checked: `wide` tells whether four-double loads may read
/// their ends): their forces on their first ends, energies and damping powers, at `x`, `v`.
///
/// # Safety
/// The CPU has AVX2; `a` holds springs `s..s + 4`, every end lies in `x` and `v`, and
/// `wide` only when the fourth double past each end does too.
#[inline(always)]
unsafe fn checked_group(
    a: &SpringArrays,
    s: usize,
    wide: bool,
    x: *const f64,
    v: *const f64,
) -> ([__m256d; 4], __m256d, __m256d) {
    // SAFETY: the caller's.
    unsafe {
        let (ip, jp) = (a.i.as_ptr().add(s), a.j.as_ptr().add(s));
        let i = [
            *ip as usize,
            *ip.add(1) as usize,
            *ip.add(2) as usize,
            *ip.add(3) as usize,
        ];
        let j = [
            *jp as usize,
            *jp.add(1) as usize,
            *jp.add(2) as usize,
            *jp.add(3) as usize,
        ];
        let e = Ends {
            i3: [3 * i[0], 3 * i[1], 3 * i[2], 3 * i[3]],
            j3: [3 * j[0], 3 * j[1], 3 * j[2], 3 * j[3]],
            four: wide,
        };
        let (d, vr) = (to_lanes(differences(x, &e)), to_lanes(differences(v, &e)));
        let [scale, energy, power] = damped_terms_lanes(
            d,
            vr,
            _mm256_loadu_pd(a.k.as_ptr().add(s)),
            _mm256_loadu_pd(a.rest_length.as_ptr().add(s)),
            _mm256_loadu_pd(a.c.as_ptr().add(s)),
        );
        let fs = from_lanes(
            _mm256_mul_pd(d[0], scale),
            _mm256_mul_pd(d[1], scale),
            _mm256_mul_pd(d[2], scale),
        );
        (fs, energy, power)
    }
}

/// Which particles a padded scatter adds to: all of them (`ALL`), those below a split
/// (`BELOW`), or those from it on (`FROM`): the one-thread pass and the two halves of
/// [`crate::SpringPartition`].
pub(crate) const ALL: u8 = 0;
/// See [`ALL`].
pub(crate) const BELOW: u8 = 1;
/// See [`ALL`].
#[cfg_attr(not(feature = "parallel"), allow(dead_code))]
pub(crate) const FROM: u8 = 2;

/// True when a scatter over `OWNED` particles (split at `split`) adds to particle `p`.
#[inline(always)]
fn owns<const OWNED: u8>(p: usize, split: usize) -> bool {
    match OWNED {
        ALL => true,
        BELOW => p < split,
        _ => p >= split,
    }
}

/// `pad[p - base] += add` when particle `p` is `OWNED` (split at `split`).
///
/// # Safety
/// The CPU has AVX2; `pad` holds `p - base` when `p` is owned.
#[inline(always)]
unsafe fn add_padded<const OWNED: u8>(
    (pad, base, split): (*mut PaddedForce, usize, usize),
    p: u32,
    add: __m256d,
) {
    let p = p as usize;
    if owns::<OWNED>(p, split) {
        // SAFETY: the caller's; a `PaddedForce` is four doubles aligned to 32 bytes.
        unsafe {
            let at = pad.add(p - base) as *mut f64;
            _mm256_store_pd(at, _mm256_add_pd(_mm256_load_pd(at), add));
        }
    }
}

/// The lane scatter of `super::scatter_lanes` into padded forces over the `OWNED` particles of
/// `a`'s checked springs: `pad[p - base]` holds particle `p`'s force in its first three
/// doubles (the fourth is scratch), `base` being 0 for [`ALL`] and [`BELOW`] (split at
/// `pad.len()`) and the split for [`FROM`]. One load, one add and one store an end, the
/// adds in scene order, so the bits of the scatter into `f`.
///
/// # Safety
/// The CPU has AVX2, and `checked` was made from `a`.
///
/// # Panics
/// If `x` or `v` holds fewer particles than `checked`, or `pad` does not hold every owned
/// particle.
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn scatter_padded<const LEDGER: bool, const OWNED: u8>(
    a: &SpringArrays,
    checked: &CheckedSprings,
    x: &[f64],
    v: &[f64],
    (pad, base): (&mut [PaddedForce], usize),
    mut each: impl FnMut(usize, f64, f64),
) {
    let n = checked.particles;
    assert!(
        x.len() >= 3 * n && v.len() >= 3 * n && a.len() == checked.springs,
        "positions and velocities of {n} particles, {} springs",
        checked.springs
    );
    let holds = match OWNED {
        ALL => base == 0 && pad.len() >= n,
        BELOW => base == 0,
        _ => base <= n && pad.len() >= n - base,
    };
    assert!(holds, "a padded force for every owned particle");
    // The split between the halves: `pad.len()` for `BELOW`, `base` for `FROM`.
    let split = if OWNED == BELOW { pad.len() } else { base };
    let (xp, vp) = (x.as_ptr(), v.as_ptr());
    let out = (pad.as_mut_ptr(), base, split);
    let (mut e, mut p) = ([0.0; 4], [0.0; 4]);
    for (g, &wide) in checked.wide.iter().enumerate() {
        let s = 4 * g;
        // SAFETY: the CPU has AVX2 (the caller's); `checked` holds the group's bounds and
        // `holds` those of `pad`.
        unsafe {
            let (fs, energy, power) = checked_group(a, s, wide, xp, vp);
            if LEDGER {
                _mm256_storeu_pd(e.as_mut_ptr(), energy);
                _mm256_storeu_pd(p.as_mut_ptr(), power);
            }
            let (ip, jp) = (a.i.as_ptr().add(s), a.j.as_ptr().add(s));
            for t in 0..4 {
                add_padded::<OWNED>(out, *ip.add(t), fs[t]);
                // `+= -f_s` at the second end, as the scatter loop negates it.
                let minus = _mm256_xor_pd(fs[t], _mm256_set1_pd(-0.0));
                add_padded::<OWNED>(out, *jp.add(t), minus);
                if LEDGER {
                    each(s + t, e[t], p[t]);
                }
            }
        }
    }
    for s in 4 * checked.wide.len()..a.len() {
        let (fs, e, p) = super::spring_force(a, s, x, v);
        for (end, sign) in [(a.i[s] as usize, 0u64), (a.j[s] as usize, 1 << 63)] {
            if owns::<OWNED>(end, split) {
                let slot = &mut pad[end - base].0;
                for c in 0..3 {
                    slot[c] += f64::from_bits(fs[c].to_bits() ^ sign);
                }
            }
        }
        if LEDGER {
            each(s, e, p);
        }
    }
}
