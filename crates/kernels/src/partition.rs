//! The damped spring force on two threads with the bits of one: the particles split in two
//! halves, each thread walks, in scene order, the springs with an end in its half and adds
//! their forces to its own ends only. Each particle then receives its springs' forces in
//! scene order, as the one-thread scatter loop adds them; a spring across the halves is
//! computed by both threads (the same operations, so the same value).
use crate::damped_force::scatter_lanes;
use crate::padded::{CheckedSprings, PaddedForce};
use crate::shared::SharedPositions;
use crate::SpringArrays;

/// The springs of a [`DampedSpringKernel`](crate::DampedSpringKernel) split for two threads:
/// half `h` holds, in scene order, the springs with an end among its particles.
#[derive(Debug, Clone, PartialEq)]
pub struct SpringPartition {
    /// Particles `0..split` form the first half, `split..particles` the second.
    split: usize,
    particles: usize,
    /// Springs given (each half's energies are written at these indices).
    springs: usize,
    halves: [SpringArrays; 2],
    /// Each half's springs' indices in the springs given, [`OTHER_HALF`] set on a spring
    /// whose first end lies in the other half (that half records its energy).
    scene_index: [Vec<u32>; 2],
    /// Each half's springs checked for the padded scatter.
    checked: [CheckedSprings; 2],
}

/// The bit of [`SpringPartition`]'s scene indices that marks a spring recorded by the other
/// half.
const OTHER_HALF: u32 = 1 << 31;

impl SpringPartition {
    /// The split of `springs` over `particles` particles at the particle that balances the
    /// two halves' spring counts.
    ///
    /// # Panics
    /// If a spring's end is not below `particles`, or there are 2^31 springs or more.
    pub fn new(springs: &SpringArrays, particles: usize) -> Self {
        assert!(springs.len() < 1 << 31, "fewer than 2^31 springs");
        let split = balanced_split(springs, particles);
        let half = |low: bool| {
            let (mut h, mut index) = (SpringArrays::default(), Vec::new());
            for s in 0..springs.len() {
                let (i, j) = (springs.i[s] as usize, springs.j[s] as usize);
                assert!(
                    i < particles && j < particles,
                    "spring {s} ends below {particles}"
                );
                if (i < split) == low || (j < split) == low {
                    h.push(i, j, springs.k[s], springs.rest_length[s], springs.c[s]);
                    let other = if (i < split) == low { 0 } else { OTHER_HALF };
                    index.push(s as u32 | other);
                }
            }
            (h, index)
        };
        let ((low, low_index), (high, high_index)) = (half(true), half(false));
        Self {
            split,
            particles,
            springs: springs.len(),
            checked: [
                CheckedSprings::new(&low, particles),
                CheckedSprings::new(&high, particles),
            ],
            halves: [low, high],
            scene_index: [low_index, high_index],
        }
    }

    /// The first particle of the second half.
    pub fn split(&self) -> usize {
        self.split
    }

    /// Springs each half walks (a spring across the halves counts in both).
    pub fn springs_per_half(&self) -> [usize; 2] {
        [self.halves[0].len(), self.halves[1].len()]
    }

    /// Add the forces at `x`, `v` (flat `3n`) to `f`, the halves on two threads of the current
    /// rayon pool: the bits of [`scatter`](crate::scatter).
    ///
    /// # Panics
    /// If a slice holds fewer than the partition's particles.
    pub fn add_forces(&self, x: &[f64], v: &[f64], f: &mut [f64]) {
        let (split, n) = (self.split, self.particles);
        let (low, high) = f[..3 * n].split_at_mut(3 * split);
        let [first, second] = &self.halves;
        let none = |_, _, _| {};
        rayon::join(
            || scatter_lanes::<false>(first, x, v, (low, 0), |p| p < split, none),
            || scatter_lanes::<false>(second, x, v, (high, split), |p| p >= split, none),
        );
    }

    /// [`add_forces`](Self::add_forces), writing each spring's energy (J) and damping power
    /// (W) at its index in the springs given into `energy` and `power` (each spring once, by
    /// the half of its first end).
    ///
    /// # Panics
    /// If a slice holds fewer than the partition's particles or springs.
    pub fn add_forces_energy_and_power(
        &self,
        x: &[f64],
        v: &[f64],
        f: &mut [f64],
        (energy, power): (&mut [f64], &mut [f64]),
    ) {
        assert!(
            energy.len() >= self.springs && power.len() >= self.springs,
            "an energy and a power per spring"
        );
        let (split, n) = (self.split, self.particles);
        let (low, high) = f[..3 * n].split_at_mut(3 * split);
        let (e, p) = (SharedPositions::new(energy), SharedPositions::new(power));
        let record = |index| recorder(index, e, p);
        let [first, second] = &self.halves;
        let [first_index, second_index] = &self.scene_index;
        let (low_owns, high_owns) = (|p| p < split, |p| p >= split);
        rayon::join(
            || scatter_lanes::<true>(first, x, v, (low, 0), low_owns, record(first_index)),
            || scatter_lanes::<true>(second, x, v, (high, split), high_owns, record(second_index)),
        );
    }
}

impl SpringPartition {
    /// [`add_forces`](Self::add_forces) through padded forces, `pad` one slot a particle
    /// (each thread copies its half of `f` in and out): the same adds, the same bits.
    ///
    /// # Panics
    /// If a slice holds fewer than the partition's particles, or the CPU has no AVX2.
    #[cfg(target_arch = "x86_64")]
    pub(crate) fn add_forces_padded(
        &self,
        x: &[f64],
        v: &[f64],
        f: &mut [f64],
        pad: &mut [PaddedForce],
    ) {
        let none = |_, _, _| {};
        self.run_padded::<false>(x, v, f, pad, [none, none]);
    }

    /// [`add_forces_energy_and_power`](Self::add_forces_energy_and_power) through padded
    /// forces, as [`add_forces_padded`](Self::add_forces_padded).
    ///
    /// # Panics
    /// If a slice holds fewer than the partition's particles or springs, or the CPU has no
    /// AVX2.
    #[cfg(target_arch = "x86_64")]
    pub(crate) fn add_forces_energy_and_power_padded(
        &self,
        x: &[f64],
        v: &[f64],
        f: &mut [f64],
        (energy, power): (&mut [f64], &mut [f64]),
        pad: &mut [PaddedForce],
    ) {
        assert!(
            energy.len() >= self.springs && power.len() >= self.springs,
            "an energy and a power per spring"
        );
        let (e, p) = (SharedPositions::new(energy), SharedPositions::new(power));
        let [first_index, second_index] = &self.scene_index;
        let each = [recorder(first_index, e, p), recorder(second_index, e, p)];
        self.run_padded::<true>(x, v, f, pad, each);
    }

    /// Both halves on two threads of the current rayon pool, each loading its particles'
    /// forces into its part of `pad`, scattering its springs there and storing them back.
    #[cfg(target_arch = "x86_64")]
    fn run_padded<const LEDGER: bool>(
        &self,
        x: &[f64],
        v: &[f64],
        f: &mut [f64],
        pad: &mut [PaddedForce],
        [each_low, each_high]: [impl FnMut(usize, f64, f64) + Send; 2],
    ) {
        use crate::damped_force::avx2::{BELOW, FROM};
        // The padded scatter is AVX2 code (a cached check; the kernel hands out its padded
        // forces only where it holds).
        assert!(crate::simd::has_avx2(), "the padded scatter needs AVX2");
        let (split, n) = (self.split, self.particles);
        let (low, high) = f[..3 * n].split_at_mut(3 * split);
        let (pad_low, pad_high) = pad[..n].split_at_mut(split);
        let ([first, second], [first_checked, second_checked]) = (&self.halves, &self.checked);
        rayon::join(
            || half::<LEDGER, BELOW>((first, first_checked), x, v, (low, pad_low, 0), each_low),
            || {
                half::<LEDGER, FROM>(
                    (second, second_checked),
                    x,
                    v,
                    (high, pad_high, split),
                    each_high,
                )
            },
        );
    }
}

/// One half of [`SpringPartition::run_padded`]: its forces `f` (particles from `base`) loaded
/// into `pad`, its springs scattered there over the `OWNED` particles, and stored back.
#[cfg(target_arch = "x86_64")]
fn half<const LEDGER: bool, const OWNED: u8>(
    (springs, checked): (&SpringArrays, &CheckedSprings),
    x: &[f64],
    v: &[f64],
    (f, pad, base): (&mut [f64], &mut [PaddedForce], usize),
    each: impl FnMut(usize, f64, f64),
) {
    PaddedForce::load(pad, f);
    // SAFETY: the CPU has AVX2 (`run_padded` asserts it); `checked` was made from `springs`.
    unsafe {
        crate::damped_force::avx2::scatter_padded::<LEDGER, OWNED>(
            springs,
            checked,
            x,
            v,
            (&mut *pad, base),
            each,
        )
    };
    PaddedForce::store(pad, f);
}

/// The callback of one half's lane scatter: spring `k` of the half, at scene index
/// `index[k]`, has its energy and power written there unless the other half records it.
fn recorder(
    index: &[u32],
    energy: SharedPositions,
    power: SharedPositions,
) -> impl FnMut(usize, f64, f64) + '_ {
    move |k, e, p| {
        let s = index[k];
        if s & OTHER_HALF == 0 {
            // SAFETY: `s` is below the springs' count (asserted by the caller); each
            // spring's entry is written by one half only.
            unsafe {
                energy.set(s as usize, e);
                power.set(s as usize, p);
            }
        }
    }
}

/// The particle `p` that makes the springs with an end below `p` as many as those with an
/// end at or above it, as near as a particle boundary allows.
fn balanced_split(springs: &SpringArrays, particles: usize) -> usize {
    // A spring counts for the halves of its lower and its higher end.
    let mut low_ends = vec![0usize; particles + 1];
    let mut high_ends = vec![0usize; particles + 1];
    for (&i, &j) in springs.i.iter().zip(&springs.j) {
        let (a, b) = (i.min(j) as usize, i.max(j) as usize);
        low_ends[a.min(particles)] += 1;
        high_ends[b.min(particles)] += 1;
    }
    // first(p): springs with an end below p (their lower end is); second(p): springs with an
    // end at or above p (their higher end is).
    let total = springs.len();
    let (mut first, mut second) = (0usize, total);
    let mut best = (usize::MAX, particles / 2);
    for p in 0..=particles {
        let gap = first.abs_diff(second);
        if gap < best.0 {
            best = (gap, p);
        }
        first += low_ends[p];
        second -= high_ends[p];
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chain_splits_in_the_middle_and_shares_the_spring_across() {
        let mut a = SpringArrays::default();
        for p in 0..9 {
            a.push(p, p + 1, 1.0, 1.0, 0.0);
        }
        let part = SpringPartition::new(&a, 10);
        assert_eq!(part.split(), 5);
        // Springs 0-1 .. 4-5 below (4-5 has its end 4 there), 4-5 .. 8-9 above.
        assert_eq!(part.springs_per_half(), [5, 5]);
    }
}
