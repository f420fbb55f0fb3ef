//! Particle positions (and XPBD's multipliers) written by several threads at once, each at
//! entries no other thread touches (a colour's constraints, a tether slot's particles), and
//! the two-worker loop over groups of such work.

/// A flat `f64` array (positions `3n`, or multipliers) shared across the two halves of
/// independent work. Every access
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

    /// The first entry's address (valid while the array is borrowed by the caller).
    #[inline(always)]
    pub(crate) fn ptr(self) -> *mut f64 {
        self.ptr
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

    /// `&mut x[range]`, for as long as the caller needs it.
    ///
    /// # Safety
    /// `range` is in bounds, the array outlives the slice, and no other thread reads or
    /// writes `range` while the slice lives.
    #[cfg(feature = "parallel")]
    #[inline(always)]
    pub(crate) unsafe fn slice_mut<'a>(self, range: std::ops::Range<usize>) -> &'a mut [f64] {
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(range.start), range.len()) }
    }
}

/// True when independent work of `len` items is worth splitting across the current rayon
/// pool: at least `min_len` items and [`two_threads_available`].
#[cfg(feature = "parallel")]
pub(crate) fn worth_splitting(len: usize, min_len: usize) -> bool {
    len >= min_len && two_threads_available()
}

/// True inside a rayon pool of two threads or more (outside a pool, a `join` would hand the
/// work to the global pool and wait for it).
#[cfg(feature = "parallel")]
pub(crate) fn two_threads_available() -> bool {
    rayon::current_thread_index().is_some() && rayon::current_num_threads() >= 2
}

/// Run groups `0, 1, ..` of work in order, group `g` in `parts(g)` independent parts (`run(g,
/// part)`), on two workers of the current rayon pool: each claims the next part in order and
/// starts it once every part of the earlier groups is done. One `join` for all the groups (a
/// `join` per group costs a wake-up each); a worker that no other thread picks up runs every
/// part itself, in order, so this never waits on work that has not started.
#[cfg(feature = "parallel")]
pub(crate) fn run_groups_in_order(
    groups: usize,
    parts: impl Fn(usize) -> usize + Sync,
    run: impl Fn(usize, usize) + Sync,
) {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let (next, done) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let worker = || {
        // The group of the claimed part, and the number of parts before that group.
        let (mut group, mut before) = (0, 0);
        loop {
            let part = next.fetch_add(1, Ordering::Relaxed);
            while group < groups && part >= before + parts(group) {
                before += parts(group);
                group += 1;
            }
            if group == groups {
                return;
            }
            // Release/acquire on `done`: the earlier groups' writes are seen here.
            let mut spins = 0u32;
            while done.load(Ordering::Acquire) < before {
                spins += 1;
                if spins < 256 {
                    std::hint::spin_loop();
                } else {
                    std::thread::yield_now();
                }
            }
            run(group, part - before);
            done.fetch_add(1, Ordering::Release);
        }
    };
    rayon::join(worker, worker);
}
