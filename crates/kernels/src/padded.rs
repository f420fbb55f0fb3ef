//! Spring forces padded to four doubles a particle, and springs checked once for the loops
//! that add into them: a spring's force then reaches an end by one 32-byte load, one add and
//! one store, and the loop reads its indices unchecked.
use crate::SpringArrays;

/// One particle's force in the first three of four doubles aligned to 32 bytes (the fourth
/// is scratch), so that a spring's force is added to it by one load, one add and one store.
#[repr(C, align(32))]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct PaddedForce(pub(crate) [f64; 4]);

impl PaddedForce {
    /// `f` (flat `3n`) into `pad`, one particle a slot.
    pub(crate) fn load(pad: &mut [PaddedForce], f: &[f64]) {
        for (slot, fp) in pad.iter_mut().zip(f.chunks_exact(3)) {
            slot.0 = [fp[0], fp[1], fp[2], 0.0];
        }
    }

    /// `pad` back into `f` (flat `3n`).
    pub(crate) fn store(pad: &[PaddedForce], f: &mut [f64]) {
        for (slot, fp) in pad.iter().zip(f.chunks_exact_mut(3)) {
            fp.copy_from_slice(&slot.0[..3]);
        }
    }
}

/// Springs checked once for the padded scatter: every end below `particles`, and for each
/// full group of four springs whether four-double loads may read its ends (none is the last
/// particle).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CheckedSprings {
    pub(crate) particles: usize,
    pub(crate) springs: usize,
    pub(crate) wide: Vec<bool>,
}

impl CheckedSprings {
    /// The check of `a` over `particles` particles.
    ///
    /// # Panics
    /// If a spring's end is not below `particles`.
    pub(crate) fn new(a: &SpringArrays, particles: usize) -> Self {
        let below = |p: &u32| (*p as usize) < particles;
        assert!(
            a.i.iter().all(below) && a.j.iter().all(below),
            "every spring's ends below {particles}"
        );
        let wide =
            a.i.chunks_exact(4)
                .zip(a.j.chunks_exact(4))
                .map(|(i, j)| i.iter().chain(j).all(|&p| p as usize + 1 < particles))
                .collect();
        Self {
            particles,
            springs: a.len(),
            wide,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A group of four springs may take 32-byte loads of its ends only when none of them is
    /// the last particle (the fourth double past it would lie outside `x` and `v`); the
    /// remainder past the last full group has no flag. Seen failing with the last particle
    /// allowed.
    #[test]
    fn only_groups_clear_of_the_last_particle_load_wide() {
        let mut a = SpringArrays::default();
        for (i, j) in [
            (0, 1),
            (1, 2),
            (2, 3),
            (3, 8),
            (4, 5),
            (5, 9),
            (6, 7),
            (7, 8),
            (9, 0),
        ] {
            a.push(i, j, 1.0, 1.0, 0.0);
        }
        let checked = CheckedSprings::new(&a, 10);
        assert_eq!(checked.wide, [true, false]);
        assert_eq!((checked.particles, checked.springs), (10, 9));
        let refused = std::panic::catch_unwind(|| CheckedSprings::new(&a, 9));
        assert!(refused.is_err(), "an end at particle 9 of 9 is refused");
    }
}
