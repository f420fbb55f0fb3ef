//! Long-range attachments ("tethers", Kim, Chentanez, Müller 2012): each free particle is
//! kept within a distance of its nearest pinned particles. Algorithm: `docs/methods.md`,
//! "XPBD", "Tethers".
use crate::shared::SharedPositions;
use std::ops::Range;

/// Most pinned particles a free particle is tethered to.
pub const MAX_TETHERS_PER_PARTICLE: usize = 4;

/// Free particles a tether slot needs before the pass splits it across two threads of the
/// current rayon pool (feature `parallel`). Measured on cloth-64 (docs/benchmarks.md,
/// "Kernels: XPBD and tethers").
pub const TETHER_SPLIT_MIN_PARTICLES: usize = 4096;

/// Tethers solved together: gathered, solved lanes at a time, then scattered.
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
    /// `x_i = x_p + (D / l) (x_i - x_p)`. Pinned particles are read, never written. A slot
    /// of [`TETHER_SPLIT_MIN_PARTICLES`] or more is split across two threads of the current
    /// rayon pool (feature `parallel`); the bits are the same.
    ///
    /// # Panics
    /// If `x` is shorter than the particles the tethers were set up for.
    pub fn project(&self, x: &mut [f64]) {
        assert!(x.len() >= 3 * self.particles, "a position per particle");
        let x = SharedPositions::new(x);
        let per_slot = self.free.len();
        for k in 0..self.slots {
            self.project_slot(k * per_slot, 0..per_slot, x);
        }
    }

    /// The tethers `base + f` for the free particles `f` of `range`, one slot's, in two
    /// halves on two threads when there are enough.
    fn project_slot(&self, base: usize, range: Range<usize>, x: SharedPositions) {
        #[cfg(feature = "parallel")]
        if crate::shared::worth_splitting(range.len(), TETHER_SPLIT_MIN_PARTICLES) {
            let mid = range.start + (range.len() / 2).next_multiple_of(LANES);
            rayon::join(
                || self.project_independent(base, range.start..mid, x),
                || self.project_independent(base, mid..range.end, x),
            );
            return;
        }
        self.project_independent(base, range, x);
    }

    /// The tethers `base + f`, `f` in `range` (distinct free particles), `LANES` at a time.
    fn project_independent(&self, base: usize, range: Range<usize>, x: SharedPositions) {
        let mut start = range.start;
        while start < range.end {
            let m = LANES.min(range.end - start);
            // Lanes in structure-of-arrays order, so the length and scale loop vectorises.
            let mut d = [[0.0; LANES]; 3];
            let mut xp = [[0.0; LANES]; 3];
            for t in 0..m {
                let (f, s) = (start + t, base + start + t);
                let (a, p) = (3 * self.free[f] as usize, 3 * self.pin[s] as usize);
                for k in 0..3 {
                    // SAFETY: every index is below `self.particles` (asserted against
                    // `x.len()` in `project`); a slot holds each free particle once and
                    // pinned particles are only read, so no other thread writes `a` or `p`.
                    let (xi, xpk) = unsafe { (x.get(a + k), x.get(p + k)) };
                    xp[k][t] = xpk;
                    d[k][t] = xi - xpk;
                }
            }
            let rest = &self.rest_length[base + start..base + start + m];
            let mut l = [0.0; LANES];
            let mut scale = [0.0; LANES];
            for t in 0..m {
                l[t] = (d[0][t] * d[0][t] + d[1][t] * d[1][t] + d[2][t] * d[2][t]).sqrt();
                scale[t] = rest[t] / l[t];
            }
            for t in 0..m {
                if l[t] > rest[t] {
                    let a = 3 * self.free[start + t] as usize;
                    for k in 0..3 {
                        // SAFETY: as above.
                        unsafe { x.set(a + k, xp[k][t] + scale[t] * d[k][t]) };
                    }
                }
            }
            start += m;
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
