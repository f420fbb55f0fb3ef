//! The plain-loop baseline computes timestep's symplectic Euler (to round-off) and
//! allocates nothing per step; the baseline benchmark bodies run once on cloth-4.
use std::alloc::{GlobalAlloc, Layout, System as SystemAlloc};
use std::cell::Cell;
use timestep_benches::plain_loop::PlainLoop;
use timestep_benches::scene;
use timestep_integrators::by_name;
use timestep_scenes::ForceSpec;

/// Counts allocations of the current thread (the plain loop runs on the test's thread;
/// the harness's other test threads do not count).
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn allocations() -> u64 {
    ALLOCATIONS.with(|a| a.get())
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

/// Largest |a - b| over `a`, relative to the largest |a|.
fn relative_gap(a: &[f64], b: &[f64]) -> f64 {
    let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn the_plain_loop_is_timesteps_symplectic_euler_to_round_off() {
    // cloth-16 at 1e-4 s (stable) for 0.05 s, and cloth-4: same springs, damping, gravity.
    for (name, dt, steps) in [("cloth-4", 1e-3, 300), ("cloth-16", 1e-4, 500)] {
        let cloth = scene(name);
        let mut plain = PlainLoop::new(&cloth).unwrap();
        let mut stepper = by_name("symplectic-euler")
            .unwrap()
            .init(&cloth.system)
            .unwrap();
        let (mut a, mut b) = (cloth.initial.clone(), cloth.initial.clone());
        for _ in 0..steps {
            plain.step(&mut a, dt);
            stepper.step(&cloth.system, &mut b, dt).unwrap();
        }
        // The cloth has fallen and swung: the states moved far from the start.
        assert!(
            relative_gap(&a.x, &cloth.initial.x) > 1e-3,
            "{name}: nothing moved"
        );
        let (gx, gv) = (relative_gap(&a.x, &b.x), relative_gap(&a.v, &b.v));
        assert!(
            gx < 1e-12 && gv < 1e-10,
            "{name}: x gap {gx:e}, v gap {gv:e}"
        );
        assert_eq!(a.t, b.t);
    }
}

#[test]
fn the_plain_loop_is_also_the_separate_spring_and_damping_forces() {
    // cloth-8 with the springs and their dampers as two forces (the system before the fused
    // damped-spring force): the plain loop reads either, and both stay within round-off.
    let fused = scene("cloth-8");
    let mut separate = fused.try_clone().unwrap();
    separate.forces = fused
        .forces
        .iter()
        .flat_map(|spec| match spec {
            ForceSpec::DampedSprings(d) => {
                vec![ForceSpec::Springs, ForceSpec::SpringDamping(d.clone())]
            }
            other => vec![other.clone()],
        })
        .collect();
    separate.system = separate.build_system().unwrap();
    let names: Vec<_> = separate
        .system
        .force_list()
        .iter()
        .map(|f| f.name())
        .collect();
    assert_eq!(names, ["spring", "spring-damping", "gravity"]);
    let (dt, steps) = (5e-4, 400);
    let mut plain = PlainLoop::new(&separate).unwrap();
    let mut plain_fused = PlainLoop::new(&fused).unwrap();
    let init = |sc: &timestep_scenes::Scene| {
        by_name("symplectic-euler")
            .unwrap()
            .init(&sc.system)
            .unwrap()
    };
    let (mut two, mut one) = (init(&separate), init(&fused));
    let mut states = [0; 4].map(|_| fused.initial.clone());
    for _ in 0..steps {
        plain.step(&mut states[0], dt);
        plain_fused.step(&mut states[1], dt);
        two.step(&separate.system, &mut states[2], dt).unwrap();
        one.step(&fused.system, &mut states[3], dt).unwrap();
    }
    assert_eq!(
        states[0], states[1],
        "the plain loop reads both forms alike"
    );
    assert!(relative_gap(&states[0].x, &fused.initial.x) > 1e-3);
    for s in &states[2..] {
        let (gx, gv) = (
            relative_gap(&states[0].x, &s.x),
            relative_gap(&states[0].v, &s.v),
        );
        assert!(gx < 1e-12 && gv < 1e-10, "x gap {gx:e}, v gap {gv:e}");
    }
}

#[test]
fn the_plain_loop_refuses_forces_it_does_not_have() {
    let e = PlainLoop::new(&scene("damped-oscillator")).unwrap_err();
    assert!(e.contains("Drag"), "{e}");
}

#[test]
fn a_plain_step_allocates_nothing() {
    let cloth = scene("cloth-16");
    let mut plain = PlainLoop::new(&cloth).unwrap();
    let mut state = cloth.initial.clone();
    plain.step(&mut state, 1e-4);
    let before = allocations();
    for _ in 0..1000 {
        plain.step(&mut state, 1e-4);
    }
    assert_eq!(allocations() - before, 0);
    // Positive control: the counter sees an allocation.
    let before = allocations();
    let v = std::hint::black_box(vec![1.0f64; 8]);
    assert!(allocations() > before && v.len() == 8);
}
