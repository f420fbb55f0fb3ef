//! The springs' side of projective dynamics: timestep-kernels' [`PdSprings`] (the local step,
//! the pinned ends' share of the right-hand side, the incremental potential L-BFGS
//! minimises) built from the scene's damped springs.
use timestep_kernels::{PdSprings, SpringArrays};
use timestep_model::DampedSpring;

/// The springs on the rows of `free_index` (`nf` free particles; [`super::global::PINNED`]
/// for a pinned particle).
pub(crate) fn spring_terms(springs: &[DampedSpring], free_index: &[usize], nf: usize) -> PdSprings {
    let mut arrays = SpringArrays::default();
    for s in springs {
        arrays.push(
            s.spring.i,
            s.spring.j,
            s.spring.k,
            s.spring.rest_length,
            s.c,
        );
    }
    PdSprings::new(arrays, free_index.to_vec(), nf)
}
