//! After set-up and one warm-up step, 1000 steps of every method on `cloth-16` allocate
//! nothing (counting global allocator). Explicit methods at dt = 1e-4 s (stable there),
//! implicit ones at 1e-3 s.
use std::alloc::{GlobalAlloc, Layout, System as SystemAlloc};
use std::cell::Cell;
use timestep_integrators::{registry, simulate, MethodKind, RunOptions};
use timestep_scenes::builtin;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { SystemAlloc.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { SystemAlloc.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { SystemAlloc.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(|a| a.get())
}

#[test]
fn a_warm_step_allocates_nothing_for_every_method() {
    let scene = builtin("cloth-16").unwrap();
    for method in registry() {
        let info = method.info();
        let dt = if info.kind == MethodKind::Implicit {
            1e-3
        } else {
            1e-4
        };
        let mut stepper = method.init(&scene.system).unwrap();
        let mut state = scene.initial.clone();
        stepper.step(&scene.system, &mut state, dt).unwrap();
        let before = allocations();
        for _ in 0..1000 {
            stepper.step(&scene.system, &mut state, dt).unwrap();
        }
        let count = allocations() - before;
        assert_eq!(count, 0, "{}: {count} allocations in 1000 steps", info.name);
        assert!(state.is_finite());
    }
}

#[test]
fn the_simulate_loop_allocates_only_at_set_up() {
    // simulate() clones the initial state once for its rollback buffer; the steps add nothing,
    // so a run of 10 steps and one of 500 allocate the same.
    let scene = builtin("cloth-16").unwrap();
    let count = |steps: usize| {
        let mut stepper = registry()[1].init(&scene.system).unwrap(); // symplectic Euler
        let mut state = scene.initial.clone();
        let opts = RunOptions {
            dt: 1e-4,
            t_end: steps as f64 * 1e-4,
            energy_scale: Some(scene.energy_scale()),
            max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
        };
        let before = allocations();
        simulate(
            &scene.system,
            stepper.as_mut(),
            &mut state,
            &opts,
            &mut |_, _| {},
        )
        .unwrap();
        allocations() - before
    };
    assert_eq!(count(10), count(500));
}
