//! The springs' potential energy at positions `x`: each spring's `k/2 (|d| - rest)^2`
//! (`k/2 |d|^2` at rest length 0, `d = x_i - x_j`), computed four springs at a time in lanes
//! (one packed square root for the four in the AVX2 copy), summed from 0 spring after spring
//! in scene order. So the bits are those of the plain loop ([`potential_energy_plain`]), and
//! of the energy [`damped_terms`](crate::damped_terms) gives a spring. It is the pass the
//! energy test of every run makes after each step of a method whose forces do not report the
//! energy (XPBD, projective dynamics, the implicit methods).
use crate::SpringArrays;

#[cfg(target_arch = "x86_64")]
mod avx2;

/// Springs whose energies are computed together.
const ENERGY_LANES: usize = 4;

/// Spring `s`'s potential energy at `x` (flat `3n`): the operations of `damped_terms`.
#[inline(always)]
fn spring_energy(a: &SpringArrays, s: usize, x: &[f64]) -> f64 {
    let (i, j) = (3 * a.i[s] as usize, 3 * a.j[s] as usize);
    let (xi, xj) = (&x[i..i + 3], &x[j..j + 3]);
    let d = [xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]];
    let l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let (k, rest) = (a.k[s], a.rest_length[s]);
    let e = l2.sqrt() - rest;
    0.5 * k * if rest == 0.0 { l2 } else { e * e }
}

/// The potential energy (J) of the springs `a` at positions `x` (flat `3n`), summed in scene
/// order.
///
/// # Panics
/// If a spring's end has no position in `x`.
pub fn potential_energy(a: &SpringArrays, x: &[f64]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::has_avx2() {
        // SAFETY: the CPU has AVX2.
        return unsafe { potential_energy_avx2(a, x) };
    }
    potential_energy_lanes(a, x)
}

/// [`potential_energy`] in AVX2 intrinsics (`avx2.rs`; the same bits).
///
/// # Safety
/// The CPU has AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn potential_energy_avx2(a: &SpringArrays, x: &[f64]) -> f64 {
    // SAFETY: the caller's (the CPU has AVX2).
    unsafe { avx2::potential_energy(a, x) }
}

/// [`potential_energy`] in the portable form: [`ENERGY_LANES`] energies computed together,
/// then added in order.
fn potential_energy_lanes(a: &SpringArrays, x: &[f64]) -> f64 {
    let full = a.len() - a.len() % ENERGY_LANES;
    let mut u = 0.0;
    for s in (0..full).step_by(ENERGY_LANES) {
        let mut e = [0.0; ENERGY_LANES];
        for (t, e) in e.iter_mut().enumerate() {
            *e = spring_energy(a, s + t, x);
        }
        for e in e {
            u += e;
        }
    }
    add_one_at_a_time(a, full, x, u)
}

/// `u` plus the energies of springs `from..` of `a`, one at a time (the lane loops' remainder).
#[inline(always)]
fn add_one_at_a_time(a: &SpringArrays, from: usize, x: &[f64], mut u: f64) -> f64 {
    for s in from..a.len() {
        u += spring_energy(a, s, x);
    }
    u
}

/// The plain loop: each spring's energy at `x` added to a sum from 0, in scene order; the
/// bits every other form reproduces.
pub fn potential_energy_plain(a: &SpringArrays, x: &[f64]) -> f64 {
    let mut u = 0.0;
    for s in 0..a.len() {
        u += spring_energy(a, s, x);
    }
    u
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    /// The AVX2 copy, the portable lanes and the plain loop give the same bits on springs of
    /// rest length 0 and positive, one with coincident ends, with a remainder of two.
    #[test]
    fn the_avx2_energy_gives_the_plain_loops_bits() {
        if !crate::simd::has_avx2() {
            return;
        }
        let mut a = SpringArrays::default();
        for s in 0..23 {
            let rest = if s % 3 == 0 { 0.0 } else { 0.05 * s as f64 };
            a.push(s, (s * 7 + 3) % 24, 100.0 + s as f64, rest, 0.0);
        }
        a.push(5, 5, 10.0, 0.2, 0.0);
        a.push(2, 9, 30.0, 0.0, 0.0);
        a.push(9, 4, 40.0, 0.3, 0.0);
        let x: Vec<f64> = (0..72).map(|k| (k as f64 * 0.61).sin()).collect();
        let plain = potential_energy_plain(&a, &x);
        assert!(plain > 0.0);
        assert_eq!(plain.to_bits(), potential_energy_lanes(&a, &x).to_bits());
        // SAFETY: the CPU has AVX2 (checked above).
        let avx2 = unsafe { potential_energy_avx2(&a, &x) };
        assert_eq!(plain.to_bits(), avx2.to_bits());
    }
}
