//! Particle positions written by several threads at once, each at particles no other thread
//! touches (a colour's constraints, a tether slot's particles).

/// A flat `3n` position array shared across the two halves of independent work. Every access
/// is unchecked: the caller proves the index is in bounds and that no other thread writes it.
#[derive(Clone, Copy)]
pub(crate) struct SharedPositions {
    ptr: *mut f64,
}

// SAFETY: the kernels only hand a `SharedPositions` to work that touches disjoint particles
// (checked at set-up: a colour shares no particle, a tether slot holds each particle once).
unsafe impl Send for SharedPositions {}
unsafe impl Sync for SharedPositions {}

impl SharedPositions {
    /// Positions of `x`, valid while `x` is borrowed by the caller.
    pub(crate) fn new(x: &mut [f64]) -> Self {
        Self {
            ptr: x.as_mut_ptr(),
        }
    }

    /// `x[index]`.
    ///
    /// # Safety
    /// `index` is in bounds and no other thread writes it meanwhile.
    #[inline(always)]
    pub(crate) unsafe fn get(self, index: usize) -> f64 {
        unsafe { *self.ptr.add(index) }
    }

    /// `x[index] = value`.
    ///
    /// # Safety
    /// `index` is in bounds and no other thread reads or writes it meanwhile.
    #[inline(always)]
    pub(crate) unsafe fn set(self, index: usize, value: f64) {
        unsafe { *self.ptr.add(index) = value }
    }
}

/// True when independent work of `len` items is worth splitting across the current rayon
/// pool: at least `min_len` items, inside a pool of two threads or more (outside a pool, a
/// `join` would hand the work to the global pool and wait for it).
#[cfg(feature = "parallel")]
pub(crate) fn worth_splitting(len: usize, min_len: usize) -> bool {
    len >= min_len && rayon::current_thread_index().is_some() && rayon::current_num_threads() >= 2
}
