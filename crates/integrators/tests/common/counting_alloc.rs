//! A global allocator that counts allocations and reallocations made on the calling thread
//! only (a helper thread's allocations are not seen: `no_alloc.rs` counts every thread),
//! for the per-step allocation tests of the reuse and linear-solver paths. Include it with
//! `#[path = "common/counting_alloc.rs"] mod counting_alloc;`; `allocations()` reads the count.
use std::alloc::{GlobalAlloc, Layout, System as SystemAlloc};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|a| a.set(a.get() + 1));
        unsafe { SystemAlloc.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { SystemAlloc.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|a| a.set(a.get() + 1));
        unsafe { SystemAlloc.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations and reallocations on this thread since it started.
pub fn allocations() -> u64 {
    ALLOCATIONS.with(|a| a.get())
}

/// Positive control: the counter sees a known allocation (so a zero count means something).
#[test]
fn the_counter_sees_a_known_allocation() {
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 64]);
    assert!(
        allocations() > before,
        "a Vec of {} bytes was not counted",
        v.len()
    );
}
