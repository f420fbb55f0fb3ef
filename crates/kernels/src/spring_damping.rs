//! The damping part of the damped spring force alone: for each spring with `c != 0` whose ends
//! do not coincide, `f_i = ((-c (vr . d / l)) / l) d` and `f_j = -f_i` (`d = x_i - x_j`,
//! `vr = v_i - v_j`, `l = |d|`), added spring after spring in scene order. Two divisions, as
//! the model's `SpringDamping` writes the force; the energy ledger takes its damping power
//! from it after every step of a method whose forces do not report the power (XPBD,
//! projective dynamics, the implicit methods). The AVX2 copy computes four springs a register
//! by the same operations in the same order, so the bits are those of
//! [`add_damping_forces_plain`].
use crate::SpringArrays;

#[cfg(target_arch = "x86_64")]
mod avx2;

/// Spring `s`'s damping force on its first end at `x`, `v` (flat `3n`); `None` when it has
/// none (`c = 0` or coincident ends).
#[inline(always)]
fn damping_force(a: &SpringArrays, s: usize, x: &[f64], v: &[f64]) -> Option<[f64; 3]> {
    let c = a.c[s];
    let (i, j) = (3 * a.i[s] as usize, 3 * a.j[s] as usize);
    let (xi, xj, vi, vj) = (&x[i..i + 3], &x[j..j + 3], &v[i..i + 3], &v[j..j + 3]);
    let d = [xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]];
    let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    if c == 0.0 || l == 0.0 {
        return None;
    }
    let vr = [vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]];
    let along = vr[0] * d[0] + vr[1] * d[1] + vr[2] * d[2];
    let scale = -c * (along / l) / l;
    Some([d[0] * scale, d[1] * scale, d[2] * scale])
}

/// Spring `s`'s damping force added to both ends of `f` (`f_i += f_s`, `f_j += -f_s`).
#[inline(always)]
fn add_one(a: &SpringArrays, s: usize, x: &[f64], v: &[f64], f: &mut [f64]) {
    if let Some(fs) = damping_force(a, s, x, v) {
        let (i, j) = (3 * a.i[s] as usize, 3 * a.j[s] as usize);
        for c in 0..3 {
            f[i + c] += fs[c];
            f[j + c] += -fs[c];
        }
    }
}

/// Add the damping forces of the springs `a` at `x`, `v` (flat `3n`) to `f` (N), spring after
/// spring in scene order.
///
/// # Panics
/// If a spring's end has no entry in `x`, `v` or `f`.
pub fn add_damping_forces(a: &SpringArrays, x: &[f64], v: &[f64], f: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::has_avx2() {
        // SAFETY: the CPU has AVX2.
        return unsafe { add_damping_forces_avx2(a, x, v, f) };
    }
    add_damping_forces_plain(a, x, v, f);
}

/// [`add_damping_forces`] in AVX2 intrinsics (`avx2.rs`; the same bits).
///
/// # Safety
/// The CPU has AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn add_damping_forces_avx2(a: &SpringArrays, x: &[f64], v: &[f64], f: &mut [f64]) {
    // SAFETY: the caller's (the CPU has AVX2).
    unsafe { avx2::add_damping_forces(a, x, v, f) }
}

/// The plain loop: the bits every other form reproduces.
pub fn add_damping_forces_plain(a: &SpringArrays, x: &[f64], v: &[f64], f: &mut [f64]) {
    add_from(a, 0, x, v, f);
}

/// Springs `from..` of `a` one at a time (the lane loop's remainder).
#[inline(always)]
fn add_from(a: &SpringArrays, from: usize, x: &[f64], v: &[f64], f: &mut [f64]) {
    for s in from..a.len() {
        add_one(a, s, x, v, f);
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    /// The AVX2 copy gives the plain loop's bits on springs with and without dampers, one
    /// with coincident ends, with a remainder of two.
    #[test]
    fn the_avx2_damping_gives_the_plain_loops_bits() {
        if !crate::simd::has_avx2() {
            return;
        }
        let mut a = SpringArrays::default();
        for s in 0..23 {
            let c = 0.1 * (s % 4) as f64;
            a.push(s, (s * 7 + 3) % 24, 100.0, 0.05 * s as f64, c);
        }
        a.push(5, 5, 10.0, 0.2, 1.0);
        a.push(2, 9, 30.0, 0.0, 0.5);
        a.push(9, 4, 40.0, 0.3, 0.25);
        let x: Vec<f64> = (0..72).map(|k| (k as f64 * 0.61).sin()).collect();
        let v: Vec<f64> = (0..72).map(|k| (k as f64 * 0.29).cos()).collect();
        let start: Vec<f64> = (0..72).map(|k| k as f64).collect();
        let (mut plain, mut avx2) = (start.clone(), start.clone());
        add_damping_forces_plain(&a, &x, &v, &mut plain);
        assert_ne!(crate::simd::bits(&plain), crate::simd::bits(&start));
        // SAFETY: the CPU has AVX2 (checked above).
        unsafe { add_damping_forces_avx2(&a, &x, &v, &mut avx2) };
        assert_eq!(crate::simd::bits(&plain), crate::simd::bits(&avx2));
    }
}
