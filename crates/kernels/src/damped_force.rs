//! The damped spring force over [`SpringArrays`]: the scatter loop over the springs in scene
//! order (`f_i += f_s; f_j += -f_s`, spring after spring), its square roots and divisions
//! computed a few springs at a time in lanes; with AVX2 the adds go into a padded copy of the
//! forces (four doubles a particle: one load, one add, one store an end), loaded from `f`
//! before and stored back after, the same adds in the same order. Its energy and damping
//! power are summed over the springs in scene order.
//!
//! Under the `parallel` feature, from [`PARALLEL_MIN_SPRINGS`] springs on and when called
//! inside a rayon pool of more than one thread, the forces split by particle
//! ([`SpringPartition`](crate::SpringPartition): each thread adds its own particles' springs in
//! scene order), and the energy ledger takes the same split, writing each spring's energy and
//! power into a buffer at its scene index, then summing the buffers in scene order. Every
//! value is computed by the same operations in the same order, so the bits do not depend on
//! the thread count.
use crate::padded::{CheckedSprings, PaddedForce};
use crate::SpringArrays;
use std::sync::{Mutex, MutexGuard, TryLockError};

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2;

/// Below this fraction of the rest length a spring's ends count as coincident: no stiffness
/// force (there is no direction).
pub const COINCIDENT: f64 = 1e-12;

/// Spring count from which the passes split across threads (`parallel` feature). Below it one
/// thread is faster: a split costs a rayon `join` and a wake-up per evaluation, which on this
/// 2-core machine outweighed the halved work of cloth-32 (5,826 springs) and paid on cloth-40
/// (9,202) and up (docs/benchmarks.md, "Kernels: spring forces").
pub const PARALLEL_MIN_SPRINGS: usize = 8192;

/// The force on the first end, as `f_i = s d` for separation `d = x_i - x_j` and relative
/// velocity `vr = v_i - v_j`, of a spring of stiffness `k`, rest length `rest` and damping
/// `c`: the factor `s`, the spring's energy (J; `k/2 |d|^2` for `rest = 0`, else
/// `k/2 (|d| - rest)^2`) and the damping power `-c (vr . d^)^2` (W). One square root and one
/// division; selects, no branches.
#[inline(always)]
pub fn damped_terms(d: [f64; 3], vr: [f64; 3], k: f64, rest: f64, c: f64) -> (f64, f64, f64) {
    let l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let l = l2.sqrt();
    // 0 when the ends coincide (no direction: no damping). The division runs either way, so
    // the lane loops compute it packed and select.
    let inv = 1.0 / l;
    let inv = if l == 0.0 { 0.0 } else { inv };
    let e = l - rest;
    let energy = 0.5 * k * if rest == 0.0 { l2 } else { e * e };
    let stretched = -k * e * inv;
    let stiff = if rest == 0.0 {
        -k
    } else if l <= COINCIDENT * rest {
        0.0
    } else {
        stretched
    };
    let speed = (vr[0] * d[0] + vr[1] * d[1] + vr[2] * d[2]) * inv;
    let cs = c * speed;
    (stiff - cs * inv, energy, -(cs * speed))
}

/// Spring `s`'s force on its first end, its energy and its damping power at `x`, `v` (flat).
#[inline(always)]
fn spring_force(a: &SpringArrays, s: usize, x: &[f64], v: &[f64]) -> ([f64; 3], f64, f64) {
    let (i, j) = (3 * a.i[s] as usize, 3 * a.j[s] as usize);
    let (xi, xj, vi, vj) = (&x[i..i + 3], &x[j..j + 3], &v[i..i + 3], &v[j..j + 3]);
    let d = [xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]];
    let vr = [vi[0] - vj[0], vi[1] - vj[1], vi[2] - vj[2]];
    let (scale, e, p) = damped_terms(d, vr, a.k[s], a.rest_length[s], a.c[s]);
    ([d[0] * scale, d[1] * scale, d[2] * scale], e, p)
}

/// Springs solved together in the per-spring pass: gathered into lanes, `damped_terms` for all
/// of them (packed square roots and divisions), then written out.
const FORCE_LANES: usize = 4;

/// Springs `s .. s + FORCE_LANES` at once: their forces on their first ends into `out` (3
/// per spring), and their energies and damping powers. `damped_terms` per lane, its
/// operations in its order, so the bits of one spring at a time.
#[inline(always)]
fn spring_lanes(
    a: &SpringArrays,
    s: usize,
    x: &[f64],
    v: &[f64],
    out: &mut [f64],
) -> ([f64; FORCE_LANES], [f64; FORCE_LANES]) {
    const L: usize = FORCE_LANES;
    let (si, sj) = (&a.i[s..s + L], &a.j[s..s + L]);
    let (mut d, mut vr) = ([[0.0; L]; 3], [[0.0; L]; 3]);
    for t in 0..L {
        let (i, j) = (3 * si[t] as usize, 3 * sj[t] as usize);
        let (xi, xj, vi, vj) = (&x[i..i + 3], &x[j..j + 3], &v[i..i + 3], &v[j..j + 3]);
        for c in 0..3 {
            d[c][t] = xi[c] - xj[c];
            vr[c][t] = vi[c] - vj[c];
        }
    }
    let (k, rest, c) = (&a.k[s..s + L], &a.rest_length[s..s + L], &a.c[s..s + L]);
    let (mut scale, mut energy, mut power) = ([0.0; L], [0.0; L], [0.0; L]);
    for t in 0..L {
        let dt = [d[0][t], d[1][t], d[2][t]];
        let vt = [vr[0][t], vr[1][t], vr[2][t]];
        (scale[t], energy[t], power[t]) = damped_terms(dt, vt, k[t], rest[t], c[t]);
    }
    let out: &mut [f64; 3 * L] = out.try_into().expect("3 forces a spring");
    for t in 0..L {
        for m in 0..3 {
            out[3 * t + m] = d[m][t] * scale[t];
        }
    }
    (energy, power)
}

/// The scatter loop with the per-spring terms [`FORCE_LANES`] springs at a time: each lane
/// group computed packed ([`spring_lanes`]), then added to both ends spring after spring
/// (`f_i += f_s`, `f_j += -f_s`), and (with `LEDGER`) each spring's energy and damping power
/// handed to `each(s, energy, power)` in scene order: the bits of [`scatter`]. Springs of
/// `a`; an end `p` is added only when `owns(p)` (the two-thread split of
/// [`crate::SpringPartition`]; always true on one thread), at `f[3 (p - base)..]`.
#[inline(always)]
pub(crate) fn scatter_lanes<const LEDGER: bool>(
    a: &SpringArrays,
    x: &[f64],
    v: &[f64],
    (f, base): (&mut [f64], usize),
    owns: impl Fn(usize) -> bool,
    mut each: impl FnMut(usize, f64, f64),
) {
    let full = a.len() - a.len() % FORCE_LANES;
    let mut out = [0.0; 3 * FORCE_LANES];
    for s in (0..full).step_by(FORCE_LANES) {
        let (e, p) = spring_lanes(a, s, x, v, &mut out);
        for t in 0..FORCE_LANES {
            add_to_ends(a, s + t, &out[3 * t..3 * t + 3], (&mut *f, base), &owns);
            if LEDGER {
                each(s + t, e[t], p[t]);
            }
        }
    }
    scatter_one_at_a_time::<LEDGER>(a, full, x, v, (f, base), &owns, &mut each);
}

/// Spring `s`'s force `fs` on its first end added there and its negation at the second end
/// (`f_i += f_s`, `f_j += -f_s`), each end only when `owns` it, at `f[3 (p - base)..]`.
#[inline(always)]
fn add_to_ends(
    a: &SpringArrays,
    s: usize,
    fs: &[f64],
    (f, base): (&mut [f64], usize),
    owns: &impl Fn(usize) -> bool,
) {
    for (end, sign) in [(a.i[s] as usize, 0u64), (a.j[s] as usize, 1 << 63)] {
        if owns(end) {
            let fp = &mut f[3 * (end - base)..3 * (end - base) + 3];
            for c in 0..3 {
                // `+= -f_s` at the second end, as the scatter loop negates it.
                fp[c] += f64::from_bits(fs[c].to_bits() ^ sign);
            }
        }
    }
}

/// Springs `from..` of `a` one at a time, as the lane loops' remainder: each added to both
/// ends ([`add_to_ends`]), and with `LEDGER` its energy and power handed to `each`.
#[inline(always)]
fn scatter_one_at_a_time<const LEDGER: bool>(
    a: &SpringArrays,
    from: usize,
    x: &[f64],
    v: &[f64],
    (f, base): (&mut [f64], usize),
    owns: &impl Fn(usize) -> bool,
    each: &mut impl FnMut(usize, f64, f64),
) {
    for s in from..a.len() {
        let (fs, e, p) = spring_force(a, s, x, v);
        add_to_ends(a, s, &fs, (&mut *f, base), owns);
        if LEDGER {
            each(s, e, p);
        }
    }
}

/// Each particle's incident springs in scene order (compressed rows): entry `s << 1` for a
/// spring whose first end it is, `s << 1 | 1` for its second end.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpringIncidence {
    /// Particle `p`'s entries are `entries[start[p]..start[p + 1]]`.
    start: Vec<u32>,
    entries: Vec<u32>,
}

impl SpringIncidence {
    /// The incidence of `springs` over `particles` particles.
    ///
    /// # Panics
    /// If a spring's end is not below `particles`, or there are 2^31 springs or more.
    pub fn new(springs: &SpringArrays, particles: usize) -> Self {
        assert!(springs.len() < 1 << 31, "fewer than 2^31 springs");
        let mut count = vec![0u32; particles + 1];
        for (&i, &j) in springs.i.iter().zip(&springs.j) {
            count[i as usize + 1] += 1;
            count[j as usize + 1] += 1;
        }
        for p in 0..particles {
            count[p + 1] += count[p];
        }
        let start = count.clone();
        let mut entries = vec![0u32; 2 * springs.len()];
        for (s, (&i, &j)) in springs.i.iter().zip(&springs.j).enumerate() {
            for (end, p) in [(0, i), (1, j)] {
                let slot = &mut count[p as usize];
                entries[*slot as usize] = (s as u32) << 1 | end;
                *slot += 1;
            }
        }
        Self { start, entries }
    }

    /// Number of particles.
    pub fn particles(&self) -> usize {
        self.start.len() - 1
    }

    /// Particle `p`'s entries, in scene order.
    #[inline(always)]
    fn of(&self, p: usize) -> &[u32] {
        &self.entries[self.start[p] as usize..self.start[p + 1] as usize]
    }
}

/// Per-spring buffers of the two-thread energy ledger, sized once.
#[cfg(feature = "parallel")]
#[derive(Debug, Default)]
struct Scratch {
    /// Each spring's energy (J) and damping power (W), in scene order.
    energy: Vec<f64>,
    power: Vec<f64>,
}

/// The damped spring force of a list of springs over a fixed number of particles: the
/// springs (checked once), the padded forces the AVX2 loop adds into, and under `parallel`
/// their two-thread split and the per-spring buffers of the ledger (all allocated once, at
/// construction).
#[derive(Debug)]
pub struct DampedSpringKernel {
    springs: SpringArrays,
    particles: usize,
    /// The forces on two threads: each adds to its own half of the particles.
    #[cfg(feature = "parallel")]
    partition: crate::SpringPartition,
    /// Taken per call with `try_lock`; a call that finds it taken (the same kernel evaluated
    /// on two threads at once) runs the one-thread loop instead, which needs no buffer.
    #[cfg(feature = "parallel")]
    scratch: Mutex<Scratch>,
    /// The one-thread pass's padded forces (one slot a particle), taken with `try_lock` as
    /// `scratch` is; a call that finds it taken scatters into `f` itself (the same bits).
    padded: Mutex<Vec<PaddedForce>>,
    /// `springs` checked for the padded scatter.
    checked: CheckedSprings,
}

impl DampedSpringKernel {
    /// The kernel of `springs` over `particles` particles.
    ///
    /// # Panics
    /// If a spring's end is not below `particles`.
    pub fn new(springs: SpringArrays, particles: usize) -> Self {
        // First, so that a spring past the particles is refused by this check's message.
        let checked = CheckedSprings::new(&springs, particles);
        #[cfg(feature = "parallel")]
        let n = springs.len();
        Self {
            particles,
            #[cfg(feature = "parallel")]
            partition: crate::SpringPartition::new(&springs, particles),
            #[cfg(feature = "parallel")]
            scratch: Mutex::new(Scratch {
                energy: vec![0.0; n],
                power: vec![0.0; n],
            }),
            padded: Mutex::new(vec![PaddedForce::default(); particles]),
            checked,
            springs,
        }
    }

    /// The springs.
    pub fn springs(&self) -> &SpringArrays {
        &self.springs
    }

    /// Number of particles.
    pub fn particles(&self) -> usize {
        self.particles
    }

    /// Add the forces at positions `x` and velocities `v` (flat `3n`) to `f` (N, flat `3n`).
    pub fn add_forces(&self, x: &[f64], v: &[f64], f: &mut [f64]) {
        self.run::<false>(x, v, f);
    }

    /// The springs' potential energy (J) at positions `x` (flat `3n`), summed in scene order
    /// ([`potential_energy`](crate::potential_energy)).
    pub fn potential_energy(&self, x: &[f64]) -> f64 {
        crate::potential_energy(&self.springs, &x[..3 * self.particles])
    }

    /// Add the springs' damping forces alone at `x`, `v` (flat `3n`) to `f`, spring after
    /// spring in scene order ([`add_damping_forces`](crate::add_damping_forces)).
    pub fn add_damping_forces(&self, x: &[f64], v: &[f64], f: &mut [f64]) {
        let n = 3 * self.particles;
        crate::add_damping_forces(&self.springs, &x[..n], &v[..n], &mut f[..n]);
    }

    /// [`add_forces`](Self::add_forces), returning the potential energy (J) and the damping
    /// power (W), each summed over the springs in scene order.
    pub fn add_forces_energy_and_power(&self, x: &[f64], v: &[f64], f: &mut [f64]) -> (f64, f64) {
        self.run::<true>(x, v, f)
    }

    /// The padded forces when the CPU has AVX2 and no other call holds them.
    fn padded(&self) -> Option<MutexGuard<'_, Vec<PaddedForce>>> {
        if !crate::simd::has_avx2() {
            return None;
        }
        match self.padded.try_lock() {
            Ok(padded) => Some(padded),
            // The slots are loaded from `f` before they are read: nothing to repair.
            Err(TryLockError::Poisoned(poisoned)) => Some(poisoned.into_inner()),
            Err(TryLockError::WouldBlock) => None,
        }
    }

    #[inline(always)]
    fn run<const LEDGER: bool>(&self, x: &[f64], v: &[f64], f: &mut [f64]) -> (f64, f64) {
        let n = 3 * self.particles();
        let (x, v, f) = (&x[..n], &v[..n], &mut f[..n]);
        #[cfg_attr(not(target_arch = "x86_64"), allow(unused_mut))]
        let mut pad = self.padded();
        #[cfg(feature = "parallel")]
        // Only inside a pool: a call from outside would inject its jobs into the global pool,
        // whose queue allocates a block every few dozen jobs (a hot path allocates nothing).
        if self.springs.len() >= PARALLEL_MIN_SPRINGS
            && rayon::current_thread_index().is_some()
            && rayon::current_num_threads() > 1
        {
            if !LEDGER {
                match pad.as_deref_mut() {
                    #[cfg(target_arch = "x86_64")]
                    Some(pad) => self.partition.add_forces_padded(x, v, f, pad),
                    _ => self.partition.add_forces(x, v, f),
                }
                return (0.0, 0.0);
            }
            match self.scratch.try_lock() {
                Ok(mut scratch) => {
                    return self.ledger_on_two(&mut scratch, x, v, f, pad.as_deref_mut())
                }
                // The buffers are overwritten before they are read: a panic elsewhere left
                // nothing to repair.
                Err(TryLockError::Poisoned(poisoned)) => {
                    let mut scratch = poisoned.into_inner();
                    return self.ledger_on_two(&mut scratch, x, v, f, pad.as_deref_mut());
                }
                Err(TryLockError::WouldBlock) => {}
            }
        }
        let (mut u, mut power) = (0.0, 0.0);
        let sum = |_, e, p| {
            u += e;
            power += p;
        };
        #[cfg(target_arch = "x86_64")]
        if let Some(pad) = pad.as_deref_mut() {
            PaddedForce::load(pad, f);
            // SAFETY: `padded` gave the slots, so the CPU has AVX2; `checked` was made from
            // `springs`.
            unsafe {
                avx2::scatter_padded::<LEDGER, { avx2::ALL }>(
                    &self.springs,
                    &self.checked,
                    x,
                    v,
                    (pad, 0),
                    sum,
                )
            };
            PaddedForce::store(pad, f);
            return (u, power);
        }
        scatter_lanes::<LEDGER>(&self.springs, x, v, (f, 0), |_| true, sum);
        (u, power)
    }

    /// The ledger on two threads: the forces by [`SpringPartition`](crate::SpringPartition)
    /// (through `pad` when given), each spring's energy and power into the buffers at its
    /// scene index, then both summed over the springs in scene order.
    #[cfg(feature = "parallel")]
    fn ledger_on_two(
        &self,
        scratch: &mut Scratch,
        x: &[f64],
        v: &[f64],
        f: &mut [f64],
        pad: Option<&mut Vec<PaddedForce>>,
    ) -> (f64, f64) {
        let Scratch { energy, power } = scratch;
        match pad {
            #[cfg(target_arch = "x86_64")]
            Some(pad) => {
                self.partition
                    .add_forces_energy_and_power_padded(x, v, f, (energy, power), pad)
            }
            _ => self
                .partition
                .add_forces_energy_and_power(x, v, f, (energy, power)),
        }
        let (mut u, mut pw) = (0.0, 0.0);
        for (e, p) in energy.iter().zip(power.iter()) {
            u += e;
            pw += p;
        }
        (u, pw)
    }
}

/// The plain loop over the springs in scene order, adding each spring's force to both ends
/// (`f_i += f_s`, `f_j += -f_s`) and summing the energy and the power: the bits every other
/// form of the kernel reproduces. Needs no buffer.
pub fn scatter(springs: &SpringArrays, x: &[f64], v: &[f64], f: &mut [f64]) -> (f64, f64) {
    let (mut u, mut power) = (0.0, 0.0);
    for s in 0..springs.len() {
        let (fs, e, p) = spring_force(springs, s, x, v);
        let (i, j) = (3 * springs.i[s] as usize, 3 * springs.j[s] as usize);
        for c in 0..3 {
            f[i + c] += fs[c];
            f[j + c] += -fs[c];
        }
        u += e;
        power += p;
    }
    (u, power)
}

/// The gather without a per-spring buffer: each particle recomputes each incident spring's
/// force (two square roots and two divisions per spring in all). The forces' bits of
/// [`scatter`]; no energy or power.
pub fn gather_recomputing(
    springs: &SpringArrays,
    incidence: &SpringIncidence,
    x: &[f64],
    v: &[f64],
    f: &mut [f64],
) {
    for (p, fp) in f.chunks_exact_mut(3).enumerate() {
        let mut acc = [fp[0], fp[1], fp[2]];
        for &e in incidence.of(p) {
            let (fs, _, _) = spring_force(springs, (e >> 1) as usize, x, v);
            let flip = u64::from(e & 1) << 63;
            for c in 0..3 {
                acc[c] += f64::from_bits(fs[c].to_bits() ^ flip);
            }
        }
        fp.copy_from_slice(&acc);
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    /// 26 springs (six full lane groups and a remainder of two) with rest lengths 0 and
    /// positive, one with coincident ends.
    fn problem() -> (SpringArrays, Vec<f64>, Vec<f64>) {
        let mut a = SpringArrays::default();
        for s in 0..23 {
            let rest = if s % 3 == 0 { 0.0 } else { 0.05 * s as f64 };
            a.push(
                s,
                (s * 7 + 3) % 24,
                100.0 + s as f64,
                rest,
                0.1 * (s % 4) as f64,
            );
        }
        a.push(5, 5, 10.0, 0.2, 1.0);
        a.push(2, 9, 30.0, 0.0, 0.5);
        a.push(9, 4, 40.0, 0.3, 0.25);
        let x: Vec<f64> = (0..72).map(|k| (k as f64 * 0.61).sin()).collect();
        let v: Vec<f64> = (0..72).map(|k| (k as f64 * 0.29).cos()).collect();
        (a, x, v)
    }

    /// Forces, energies and powers of `a`'s springs added over particles `range` (forces
    /// starting from `start`), by the padded AVX2 scatter over the `OWNED` particles: the
    /// bits of the forces and, in scene order, of each spring's energy and power.
    fn padded_run<const OWNED: u8>(
        a: &SpringArrays,
        (x, v): (&[f64], &[f64]),
        start: &[f64],
        range: std::ops::Range<usize>,
    ) -> (Vec<u64>, Vec<(usize, u64, u64)>) {
        let checked = CheckedSprings::new(a, x.len() / 3);
        let mut f = start[3 * range.start..3 * range.end].to_vec();
        let mut pad = vec![PaddedForce::default(); range.len()];
        PaddedForce::load(&mut pad, &f);
        let mut ledger = Vec::new();
        let each = |s: usize, e: f64, p: f64| ledger.push((s, e.to_bits(), p.to_bits()));
        // SAFETY: the caller checked AVX2; `checked` was made from `a`.
        unsafe {
            avx2::scatter_padded::<true, OWNED>(a, &checked, x, v, (&mut pad, range.start), each)
        };
        PaddedForce::store(&pad, &mut f);
        (crate::simd::bits(&f), ledger)
    }

    /// The padded AVX2 scatter gives the portable lane loop's bits: forces, energy and power,
    /// over all particles and over either side of a split (the two threads' halves), with
    /// groups that load wide, groups that hold the last particle, and a remainder. Seen
    /// failing with the second end's negation dropped in the lanes and in the remainder.
    #[test]
    fn the_avx2_scatter_gives_the_portable_bits() {
        if !crate::simd::has_avx2() {
            return;
        }
        let (a, x, v) = problem();
        let start: Vec<f64> = (0..72).map(|k| k as f64).collect();
        let portable = |range: std::ops::Range<usize>| {
            let mut f = start[3 * range.start..3 * range.end].to_vec();
            let mut ledger = Vec::new();
            let each = |s: usize, e: f64, p: f64| ledger.push((s, e.to_bits(), p.to_bits()));
            let owns = |p: usize| range.contains(&p);
            scatter_lanes::<true>(&a, &x, &v, (&mut f, range.start), owns, each);
            (crate::simd::bits(&f), ledger)
        };
        let (xv, split) = ((&x[..], &v[..]), 10);
        let all = portable(0..24);
        assert_eq!(all.1.len(), 26);
        assert_ne!(
            all.0,
            crate::simd::bits(&start),
            "the springs moved a force"
        );
        assert_eq!(padded_run::<{ avx2::ALL }>(&a, xv, &start, 0..24), all);
        let below = padded_run::<{ avx2::BELOW }>(&a, xv, &start, 0..split);
        assert_eq!(below, portable(0..split));
        let from = padded_run::<{ avx2::FROM }>(&a, xv, &start, split..24);
        assert_eq!(from, portable(split..24));
    }

    /// A call that finds the padded forces taken (the same kernel evaluated on another
    /// thread) runs the portable loop: the same forces, energy and power to the bit. Seen
    /// failing with the fallback's energy sum dropped.
    #[test]
    fn a_kernel_whose_padded_forces_are_taken_gives_the_same_bits() {
        let (a, x, v) = problem();
        let kernel = DampedSpringKernel::new(a, 24);
        let run = || {
            let mut f: Vec<f64> = (0..72).map(|k| k as f64).collect();
            let (u, p) = kernel.add_forces_energy_and_power(&x, &v, &mut f);
            (crate::simd::bits(&f), u.to_bits(), p.to_bits())
        };
        let free = run();
        let held = kernel.padded.lock().unwrap();
        let taken = run();
        drop(held);
        assert_eq!(free, taken);
    }
}
