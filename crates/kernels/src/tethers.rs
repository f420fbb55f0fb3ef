//! Long-range attachments ("tethers", Kim, Chentanez, Müller 2012): each free particle is
//! kept within a distance of its nearest pinned particles. Algorithm: `docs/methods.md`,
//! "XPBD", "Tethers".
use crate::shared::SharedPositions;
use std::ops::Range;

/// Most pinned particles a free particle is tethered to.
pub const MAX_TETHERS_PER_PARTICLE: usize = 4;

/// Free particles (a tether slot's length) from which the pass splits them in two halves across
/// two threads of the current rayon pool (feature `parallel`): cloth-64's 4,094 gain
/// (docs/benchmarks.md, "Kernels: the second pass").
pub const TETHER_SPLIT_MIN_PARTICLES: usize = 2048;

#[cfg(target_arch = "x86_64")]
mod avx2;

/// Tethers the portable pass solves together (gathered, solved lanes at a time, then
/// scattered; eight measured faster than four on cloth-64, docs/benchmarks.md, "Kernels"), and
/// the multiple the two-thread split falls on. The AVX2 pass takes four particles a register.
const LANES: usize = 8;

/// Every free particle's tethers, slot by slot: slot `k` holds each free particle's `k`-th
/// tether (its tethers in order of rest length, ties by pin index). Each free particle appears
/// once per slot, so a slot's tethers are independent, and visiting slot 0, 1, ... gives
/// each particle its tethers in order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tethers {
    /// Free particles, in index order.
    free: Vec<u32>,
    /// Pin of each tether, slot after slot (`slots * free.len()`).
    pin: Vec<u32>,
    /// Rest length `D` of each tether (m), as `pin`.
    rest_length: Vec<f64>,
    /// Tethers per free particle: `min(MAX_TETHERS_PER_PARTICLE, pinned particles)`.
    slots: usize,
    /// One more than the largest particle index.
    particles: usize,
}

impl Tethers {
    /// Tie each free particle (`inverse_masses` > 0) to the `min(4, P)` pinned ones
    /// (`inverse_masses` 0) nearest in the pose `x0` (flat `3n`; ties by lower index), each
    /// tether of rest length `D = slack * |x0_i - x0_p|`. Without pinned particles, there are
    /// no tethers.
    ///
    /// # Panics
    /// If `x0` has fewer than `3 * inverse_masses.len()` entries.
    pub fn new(x0: &[f64], inverse_masses: &[f64], slack: f64) -> Self {
        let n = inverse_masses.len();
        assert!(x0.len() >= 3 * n, "a position per particle");
        let pinned: Vec<usize> = (0..n).filter(|&p| inverse_masses[p] == 0.0).collect();
        let free: Vec<u32> = (0..n)
            .filter(|&p| inverse_masses[p] != 0.0)
            .map(|p| p as u32)
            .collect();
        let slots = MAX_TETHERS_PER_PARTICLE.min(pinned.len());
        let mut pin = vec![0u32; slots * free.len()];
        let mut rest_length = vec![0.0; slots * free.len()];
        let mut nearest = Vec::with_capacity(pinned.len());
        for (f, &i) in free.iter().enumerate() {
            nearest.clear();
            nearest.extend(pinned.iter().map(|&p| (distance(x0, i as usize, p), p)));
            // Nearest first, ties by lower index; then the chosen ones by rest length.
            nearest.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let mut chosen: Vec<(f64, usize)> = nearest[..slots]
                .iter()
                .map(|&(d, p)| (slack * d, p))
                .collect();
            chosen.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            for (k, &(d, p)) in chosen.iter().enumerate() {
                pin[k * free.len() + f] = p as u32;
                rest_length[k * free.len() + f] = d;
            }
        }
        Self {
            free,
            pin,
            rest_length,
            slots,
            particles: n,
        }
    }

    /// Number of tethers.
    pub fn len(&self) -> usize {
        self.pin.len()
    }

    /// True when there are no tethers (no free or no pinned particle).
    pub fn is_empty(&self) -> bool {
        self.pin.is_empty()
    }

    /// The tethers of particle `i` in the order the pass applies them: `(pin, rest length)`
    /// pairs (none for a pinned particle).
    pub fn of_particle(&self, i: usize) -> Vec<(usize, f64)> {
        let Ok(f) = self.free.binary_search(&(i as u32)) else {
            return Vec::new();
        };
        (0..self.slots)
            .map(|k| {
                let t = k * self.free.len() + f;
                (self.pin[t] as usize, self.rest_length[t])
            })
            .collect()
    }

    /// The tether pass over positions `x` (flat `3n`): for each free particle in index order,
    /// for each of its tethers in order, `l = |x_i - x_p|` and, if `l > D`,
    /// `x_i = x_p + (D / l) (x_i - x_p)`. Pinned particles are read, never written. From
    /// [`TETHER_SPLIT_MIN_PARTICLES`] free particles on, they split in two halves across two
    /// threads of the current rayon pool (feature `parallel`), each thread all the tethers of
    /// its half; the bits are the same.
    ///
    /// # Panics
    /// If `x` is shorter than the particles the tethers were set up for.
    pub fn project(&self, x: &mut [f64]) {
        assert!(x.len() >= 3 * self.particles, "a position per particle");
        let x = SharedPositions::new(x);
        let per_slot = self.free.len();
        #[cfg(feature = "parallel")]
        if crate::shared::worth_splitting(per_slot, TETHER_SPLIT_MIN_PARTICLES) {
            // The free particles in two halves, each thread all the tethers of its own.
            let mid = (per_slot / 2).next_multiple_of(LANES);
            let halves = [0..mid, mid..per_slot];
            return crate::shared::run_groups_in_order(
                1,
                |_| 2,
                |_, half| self.project_particles(halves[half].clone(), x),
            );
        }
        self.project_particles(0..per_slot, x);
    }

    /// The tethers of the free particles `range` (indices into `free`): with AVX2 each
    /// particle's in registers from slot to slot ([`Tethers::project_particles_avx2`]), else
    /// slot after slot over the range, `LANES` at a time. Each particle sees its tethers in
    /// order either way (the particles are distinct, the pins only read): the same bits.
    fn project_particles(&self, range: Range<usize>, x: SharedPositions) {
        #[cfg(target_arch = "x86_64")]
        if crate::simd::has_avx2() {
            // SAFETY: the CPU has AVX2.
            return unsafe { self.project_particles_avx2(range, x) };
        }
        let per_slot = self.free.len();
        for k in 0..self.slots {
            self.project_lanes(k * per_slot, range.clone(), x);
        }
    }

    #[inline(always)]
    fn project_lanes(&self, base: usize, range: Range<usize>, x: SharedPositions) {
        let mut start = range.start;
        while start + LANES <= range.end {
            self.project_chunk(base, start, x);
            start += LANES;
        }
        for f in start..range.end {
            self.project_one(base, f, x);
        }
    }

    /// Tethers `base + start ..` of `LANES` distinct free particles: gathered into lanes in
    /// structure-of-arrays order, length and scale for all lanes (one packed sqrt and one
    /// packed division per register), then a store per lane of either the projected or the
    /// unchanged position (a select, not a branch: about half the tethers are taut, at
    /// random).
    #[inline(always)]
    fn project_chunk(&self, base: usize, start: usize, x: SharedPositions) {
        let (mut d, mut xp, mut xi) = ([[0.0; LANES]; 3], [[0.0; LANES]; 3], [[0.0; LANES]; 3]);
        let free = &self.free[start..start + LANES];
        let pin = &self.pin[base + start..base + start + LANES];
        let rest = &self.rest_length[base + start..base + start + LANES];
        for t in 0..LANES {
            let (a, p) = (3 * free[t] as usize, 3 * pin[t] as usize);
            for k in 0..3 {
                // SAFETY: every index is below `self.particles` (asserted against `x.len()`
                // in `project`); a slot holds each free particle once and pinned particles
                // are only read, so no other thread writes `a` or `p`.
                let (xik, xpk) = unsafe { (x.get(a + k), x.get(p + k)) };
                (xi[k][t], xp[k][t]) = (xik, xpk);
                d[k][t] = xik - xpk;
            }
        }
        // Length and scale of every lane first (packed sqrt and division), then the select.
        let (mut l, mut scale) = ([0.0; LANES], [0.0; LANES]);
        for t in 0..LANES {
            l[t] = (d[0][t] * d[0][t] + d[1][t] * d[1][t] + d[2][t] * d[2][t]).sqrt();
            scale[t] = rest[t] / l[t];
        }
        let mut out = [[0.0; LANES]; 3];
        for k in 0..3 {
            for t in 0..LANES {
                let projected = xp[k][t] + scale[t] * d[k][t];
                out[k][t] = if l[t] > rest[t] { projected } else { xi[k][t] };
            }
        }
        for t in 0..LANES {
            let a = 3 * free[t] as usize;
            for (k, o) in out.iter().enumerate() {
                // SAFETY: as above.
                unsafe { x.set(a + k, o[t]) };
            }
        }
    }

    /// Tether `base + f` alone: the operations of [`Tethers::project_chunk`] for one lane.
    #[inline(always)]
    fn project_one(&self, base: usize, f: usize, x: SharedPositions) {
        let (a, p) = (3 * self.free[f] as usize, 3 * self.pin[base + f] as usize);
        // SAFETY: as in `project_chunk`.
        let xi: [f64; 3] = std::array::from_fn(|k| unsafe { x.get(a + k) });
        let xp: [f64; 3] = std::array::from_fn(|k| unsafe { x.get(p + k) });
        let d = [xi[0] - xp[0], xi[1] - xp[1], xi[2] - xp[2]];
        let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let rest = self.rest_length[base + f];
        if l > rest {
            let scale = rest / l;
            for k in 0..3 {
                // SAFETY: as above.
                unsafe { x.set(a + k, xp[k] + scale * d[k]) };
            }
        }
    }
}

/// `|x0_i - x0_p|`.
fn distance(x0: &[f64], i: usize, p: usize) -> f64 {
    let d = [
        x0[3 * i] - x0[3 * p],
        x0[3 * i + 1] - x0[3 * p + 1],
        x0[3 * i + 2] - x0[3 * p + 2],
    ];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;

    /// 30 particles on a jittered line, 3 pinned, every other one pulled out to twice the pose
    /// and the others in to half: the portable tether pass (slot after slot) and the AVX2 one
    /// (each particle's three tethers in registers) give the same bits (taut and slack lanes,
    /// chunks and remainder).
    #[test]
    fn the_avx2_copy_gives_the_baseline_bits() {
        if !crate::simd::has_avx2() {
            return;
        }
        let n = 30;
        let x0: Vec<f64> = (0..3 * n)
            .map(|c| (c as f64 * 0.37).sin() + c as f64 * 0.01)
            .collect();
        let mut w = vec![1.0; n];
        for p in [0, 7, 19] {
            w[p] = 0.0;
        }
        let tethers = Tethers::new(&x0, &w, 1.0);
        // Even particles pulled out to twice the pose (taut), odd ones in to half (slack).
        let stretched: Vec<f64> = (0..3 * n)
            .map(|c| x0[c] * if (c / 3) % 2 == 0 { 2.0 } else { 0.5 })
            .collect();
        let (mut baseline, mut avx2) = (stretched.clone(), stretched.clone());
        let per_slot = tethers.free.len();
        for k in 0..tethers.slots {
            let shared = SharedPositions::new(&mut baseline);
            tethers.project_lanes(k * per_slot, 0..per_slot, shared);
        }
        // SAFETY: the CPU has AVX2 (checked above).
        unsafe { tethers.project_particles_avx2(0..per_slot, SharedPositions::new(&mut avx2)) };
        let moved = (0..n).filter(|&p| baseline[3 * p..3 * p + 3] != stretched[3 * p..3 * p + 3]);
        let moved = moved.count();
        assert!(
            moved > 0 && moved < n - 3,
            "some tethers taut, some slack: {moved} of {n} particles moved"
        );
        assert_eq!(crate::simd::bits(&baseline), crate::simd::bits(&avx2));
    }
}
