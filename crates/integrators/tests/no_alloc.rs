//! Steps allocate nothing after set-up and one warm-up step, on every path users hit: every
//! method, every tangent mode, a step retried as half steps, the LDL^T/LU fallback, the BDF2
//! restart and a shortened last step. Each case asserts that its path was taken.
//!
//! The counter is global (an atomic over every thread), so an allocation on a helper thread
//! counts too. For that to mean anything no other test may run meanwhile: this binary has one
//! `#[test]`, which runs the cases in sequence. libtest's main thread does its bookkeeping
//! (a few allocations) just after starting the test and then only waits, so the test first
//! waits until the counter is quiet. Messages give the count on the test's own thread too.
use std::alloc::{GlobalAlloc, Layout, System as SystemAlloc};
use std::cell::Cell;
use std::hint::black_box;
use std::sync::atomic::{AtomicU64, Ordering};
use timestep_integrators::{
    by_name, by_name_with_tangent, registry, simulate, simulate_observed, Acceleration,
    BackwardEuler, Bdf2, ConstraintOrder, EnergyLedger, ImplicitOptions, Integrator,
    LinearizedBackwardEuler, MethodKind, ProjectiveDynamics, RunOptions, Stepper, TangentMode,
    Xpbd,
};
use timestep_model::{State, System};
use timestep_scenes::{builtin, Scene};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    static ON_THIS_THREAD: Cell<u64> = const { Cell::new(0) };
}

fn count_one() {
    ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
    ON_THIS_THREAD.with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { SystemAlloc.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count_one();
        unsafe { SystemAlloc.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { SystemAlloc.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        unsafe { SystemAlloc.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.load(Ordering::SeqCst)
}

fn on_this_thread() -> u64 {
    ON_THIS_THREAD.with(|c| c.get())
}

/// Allocations made (on any thread) while `f` ran, and its result. Panics naming both counts
/// if another thread allocated meanwhile: `f` runs no threads of its own here, so the global
/// and this thread's count must agree.
fn counted<R>(f: impl FnOnce() -> R) -> (u64, R) {
    let (before, mine) = (allocations(), on_this_thread());
    let r = f();
    let (n, m) = (allocations() - before, on_this_thread() - mine);
    assert_eq!(
        n, m,
        "{n} allocations, {m} of them on the test's thread: another thread ran"
    );
    (n, r)
}

/// Like [`counted`], for `f` that spawns threads: every thread's allocations, no check.
fn counted_on_all_threads<R>(f: impl FnOnce() -> R) -> (u64, R) {
    let before = allocations();
    let r = f();
    (allocations() - before, r)
}

/// Wait (at most 5 s) until no thread has allocated for 100 ms.
fn wait_until_quiet() {
    for _ in 0..50 {
        let before = allocations();
        std::thread::sleep(std::time::Duration::from_millis(100));
        if allocations() == before {
            return;
        }
    }
    panic!("other threads keep allocating: the counts would mean nothing");
}

/// The counter sees a known allocation on this thread and 1000 made on another thread.
fn positive_controls() {
    let (n, v) = counted(|| black_box(vec![1u8; 64]));
    drop(v);
    assert!(n >= 1, "a Vec allocation was not counted");
    let (n, ()) = counted_on_all_threads(|| {
        std::thread::scope(|s| {
            s.spawn(|| {
                for i in 0..1000u32 {
                    drop(black_box(vec![i; 8]));
                }
            });
        })
    });
    assert!(n >= 1000, "only {n} allocations seen from another thread");
}

/// `steps` steps of `stepper` at `dt` after set-up and one warm-up step: allocations, and the
/// sum of rejected (half-step-retried) solves in the counted steps.
fn warm_steps(
    stepper: &mut dyn Stepper,
    system: &System,
    state: &mut State,
    dt: f64,
    steps: usize,
) -> (u64, u64) {
    stepper.step(system, state, dt).unwrap();
    let mut rejected = 0u64;
    let (n, ()) = counted(|| {
        for _ in 0..steps {
            rejected += u64::from(stepper.step(system, state, dt).unwrap().rejected_steps);
        }
    });
    assert!(state.is_finite());
    (n, rejected)
}

fn implicit_dt(kind: MethodKind) -> f64 {
    if kind == MethodKind::Implicit {
        1e-3
    } else {
        1e-4
    }
}

/// Every method with its defaults on `cloth-16`: explicit at 1e-4 s, implicit at 1e-3 s.
fn every_method_with_its_defaults(cloth: &Scene) {
    for method in registry() {
        let info = method.info();
        let mut stepper = method.init(&cloth.system).unwrap();
        let mut state = cloth.initial.clone();
        let dt = implicit_dt(info.kind);
        let (n, _) = warm_steps(stepper.as_mut(), &cloth.system, &mut state, dt, 40);
        assert_eq!(n, 0, "{}: {n} allocations in 40 steps", info.name);
    }
}

/// XPBD with several passes and projective dynamics under every acceleration (the registry
/// has their defaults only), at 1/60 s; the first step of Chebyshev runs its calibration.
fn position_based_options(cloth: &Scene) {
    let mut methods: Vec<Box<dyn Integrator>> = vec![Box::new(Xpbd {
        iterations: 3,
        ..Xpbd::default()
    })];
    for order in ConstraintOrder::ALL {
        methods.push(Box::new(Xpbd {
            iterations: 2,
            tethers: Some(1.0),
            order,
            ..Xpbd::default()
        }));
    }
    for accelerate in Acceleration::ALL {
        methods.push(Box::new(ProjectiveDynamics {
            iterations: 7,
            accelerate,
        }));
    }
    for method in methods {
        let mut stepper = method.init(&cloth.system).unwrap();
        let mut state = cloth.initial.clone();
        let (n, _) = warm_steps(stepper.as_mut(), &cloth.system, &mut state, 1.0 / 60.0, 20);
        let label = format!(
            "{} {:?} {:?} {:?}",
            method.info().name,
            method.acceleration(),
            method.tethers(),
            method.constraint_order()
        );
        assert_eq!(n, 0, "{label}: {n} allocations in 20 steps");
    }
}

/// XPBD in coloured order with tethers on cloth-64 inside a rayon pool of two threads, where
/// the large colours and the tether slots are split across both (with the `parallel`
/// feature; without it the same path runs on one thread). Every thread's allocations count.
fn xpbd_split_across_two_threads() {
    let cloth = builtin("cloth-64").unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let method = Xpbd {
        tethers: Some(1.0),
        order: ConstraintOrder::Coloured,
        ..Xpbd::default()
    };
    let mut stepper = method.init(&cloth.system).unwrap();
    let mut state = cloth.initial.clone();
    let dt = 1.0 / 600.0;
    pool.install(|| stepper.step(&cloth.system, &mut state, dt).unwrap());
    // The pool's threads settle after their first jobs before the count starts.
    pool.install(|| stepper.step(&cloth.system, &mut state, dt).unwrap());
    let (n, ()) = counted_on_all_threads(|| {
        pool.install(|| {
            for _ in 0..10 {
                stepper.step(&cloth.system, &mut state, dt).unwrap();
            }
        })
    });
    assert!(state.is_finite());
    assert_eq!(
        n, 0,
        "xpbd coloured with tethers on two threads: {n} allocations in 10 steps"
    );
    // The pool's threads free their own state as they exit, after `drop` returns: wait for
    // them, or the next case counts their allocations.
    drop(pool);
    wait_until_quiet();
}

/// Every implicit method under every tangent mode. `Exact` with spring damping (cloth) has an
/// asymmetric tangent and goes to faer's sparse LU, which allocates inside its supernodal
/// factorization (docs/reliability.md); on the pendulum (no spring damping) the exact tangent
/// is symmetric and `Exact` allocates nothing either.
fn every_tangent_mode(cloth: &Scene, pendulum: &Scene) {
    let implicit = [
        "backward-euler",
        "linearized-backward-euler",
        "implicit-midpoint",
        "bdf2",
    ];
    for tangent in [
        TangentMode::Symmetric,
        TangentMode::Definite,
        TangentMode::Exact,
    ] {
        for name in implicit {
            let method = by_name_with_tangent(name, Some(tangent)).unwrap();
            assert_eq!(method.tangent(), Some(tangent), "{name}");
            for (scene, dt) in [(cloth, 1e-3), (pendulum, 0.01)] {
                let mut stepper = method.init(&scene.system).unwrap();
                let mut state = scene.initial.clone();
                let (n, _) = warm_steps(stepper.as_mut(), &scene.system, &mut state, dt, 10);
                let label = format!("{name} {tangent:?} on {}", scene.name);
                if tangent == TangentMode::Exact && scene.name == "cloth-16" {
                    assert!(
                        n > 0,
                        "{label}: the LU path no longer allocates: update the docs"
                    );
                } else {
                    assert_eq!(n, 0, "{label}: {n} allocations in 10 steps");
                }
            }
        }
    }
}

/// Two Newton iterations are too few for pendulum steps of 0.05 s: steps are retried as half
/// steps (and BDF2 restarts with backward Euler after each retry).
fn retried_half_steps(pendulum: &Scene) {
    let mut starved = ImplicitOptions::default();
    starved.newton.max_iters = 2;
    let methods: [Box<dyn Integrator>; 2] = [
        Box::new(BackwardEuler { options: starved }),
        Box::new(Bdf2 { options: starved }),
    ];
    for method in methods {
        let name = method.info().name;
        let mut stepper = method.init(&pendulum.system).unwrap();
        let mut state = pendulum.initial.clone();
        let (n, rejected) = warm_steps(stepper.as_mut(), &pendulum.system, &mut state, 0.05, 20);
        assert!(rejected > 0, "{name}: no step was retried");
        assert_eq!(
            n, 0,
            "{name}: {n} allocations in 20 steps with {rejected} retries"
        );
    }
}

/// cloth-8 squeezed to 60% in x: compressed springs make the symmetrized tangent indefinite,
/// so Cholesky fails and the solver falls back to LDL^T or LU. The stepper is warmed up on the
/// flat cloth (no fallback), so the counted steps are its first fallbacks.
fn cholesky_fallback() {
    let sc = builtin("cloth-8").unwrap();
    let mut squeezed = sc.initial.clone();
    for i in 0..sc.system.particle_count() {
        if !sc.system.particles().is_pinned(i) {
            squeezed.x[3 * i] *= 0.6;
        }
    }
    let method = LinearizedBackwardEuler {
        tangent: TangentMode::Symmetric,
        ..Default::default()
    };
    let mut stepper = method.init(&sc.system).unwrap();
    let mut state = sc.initial.clone();
    stepper.step(&sc.system, &mut state, 0.1).unwrap();
    assert_eq!(
        stepper.stats().cholesky_fallbacks,
        0,
        "the flat cloth fell back"
    );
    state.clone_from(&squeezed);
    stepper.reset();
    let (n, ()) = counted(|| {
        for _ in 0..5 {
            stepper.step(&sc.system, &mut state, 0.1).unwrap();
        }
    });
    let fallbacks = stepper.stats().cholesky_fallbacks;
    assert!(fallbacks > 0, "no fallback in the counted steps");
    assert!(state.is_finite());
    assert_eq!(
        n, 0,
        "{n} allocations in 5 steps with {fallbacks} fallbacks"
    );
}

/// A BDF2 step with a new step size restarts with a backward Euler step: the same bits as
/// backward Euler from the same state, and no allocation.
fn bdf2_restart(cloth: &Scene) {
    let dt = 1e-3;
    let mut bdf2 = by_name("bdf2").unwrap().init(&cloth.system).unwrap();
    let mut state = cloth.initial.clone();
    let (n, _) = warm_steps(bdf2.as_mut(), &cloth.system, &mut state, dt, 5);
    assert_eq!(n, 0);
    let from = state.clone();
    let (n, _) = counted(|| bdf2.step(&cloth.system, &mut state, dt / 2.0).unwrap());
    assert_eq!(n, 0, "bdf2 restart: {n} allocations");
    let mut be = by_name("backward-euler")
        .unwrap()
        .init(&cloth.system)
        .unwrap();
    let mut be_state = from.clone();
    be.step(&cloth.system, &mut be_state, dt / 2.0).unwrap();
    assert_eq!(
        state, be_state,
        "the restart step is not a backward Euler step"
    );
    // The next step at dt / 2 has history for that size: a BDF2 step, not backward Euler.
    let mut be_next = state.clone();
    bdf2.step(&cloth.system, &mut state, dt / 2.0).unwrap();
    be.step(&cloth.system, &mut be_next, dt / 2.0).unwrap();
    assert_ne!(
        state, be_next,
        "BDF2 did not use its history after the restart"
    );
}

/// `simulate` to a `t_end` 20.5 steps away: the last step is shortened to dt / 2 (a BDF2
/// restart too); allocations between the observer's first and last call are zero.
fn shortened_last_step(cloth: &Scene) {
    for method in registry() {
        let info = method.info();
        let dt = implicit_dt(info.kind);
        let mut stepper = method.init(&cloth.system).unwrap();
        let mut state = cloth.initial.clone();
        let opts = RunOptions::new(dt, 20.5 * dt, Some(cloth.energy_scale()));
        let (mut first, mut last, mut last_k, mut last_t) = (0u64, 0u64, 0usize, 0.0f64);
        let summary = simulate(
            &cloth.system,
            stepper.as_mut(),
            &mut state,
            &opts,
            &mut |k, s| {
                if k == 1 {
                    first = allocations();
                }
                last = allocations();
                last_t = s.t;
                last_k = k;
            },
        )
        .unwrap();
        assert_eq!((summary.steps, last_k), (21, 21), "{}", info.name);
        assert_eq!(last_t, 20.5 * dt, "{}", info.name);
        // `simulate` sets t = t_end after its last step whatever that step's length, so the
        // step itself is checked: an independent loop of 20 full steps and one to t_end gives
        // the same bits.
        let mut by_hand = cloth.initial.clone();
        let mut own = method.init(&cloth.system).unwrap();
        for _ in 0..20 {
            own.step(&cloth.system, &mut by_hand, dt).unwrap();
        }
        let rest = 20.5 * dt - by_hand.t;
        assert!((rest / dt - 0.5).abs() < 1e-9, "{}: {rest}", info.name);
        own.step(&cloth.system, &mut by_hand, rest).unwrap();
        assert!(
            by_hand.x == state.x && by_hand.v == state.v,
            "{}: the last step is not the shortened one",
            info.name
        );
        assert_eq!(
            last - first,
            0,
            "{}: allocations in steps 2..=21",
            info.name
        );
    }
}

/// `simulate` clones the initial state once for its rollback buffer; the steps add nothing,
/// so a run of 10 steps and one of 500 allocate the same.
fn simulate_allocates_only_at_set_up(cloth: &Scene) {
    let count = |steps: usize| {
        let mut stepper = by_name("symplectic-euler")
            .unwrap()
            .init(&cloth.system)
            .unwrap();
        let mut state = cloth.initial.clone();
        let opts = RunOptions::new(1e-4, steps as f64 * 1e-4, Some(cloth.energy_scale()));
        counted(|| {
            simulate(
                &cloth.system,
                stepper.as_mut(),
                &mut state,
                &opts,
                &mut |_, _| {},
            )
            .unwrap()
        })
        .0
    };
    assert_eq!(count(10), count(500));
}

/// `timestep run`'s loop: `simulate_observed` feeding an energy ledger (`observe_with`)
/// allocates nothing per step, for the trapezoid ledger (symplectic Euler, which hands over
/// the damping power) and the Hermite one (rk4, which computes its `dP/dt` term).
fn observed_ledger_run_allocates_only_at_set_up(cloth: &Scene) {
    for method in ["symplectic-euler", "rk4"] {
        let integrator = by_name(method).unwrap();
        let count = |steps: usize| {
            let mut stepper = integrator.init(&cloth.system).unwrap();
            let mut ledger = EnergyLedger::for_order(&cloth.system, integrator.order());
            let mut state = cloth.initial.clone();
            let opts = RunOptions::new(1e-4, steps as f64 * 1e-4, Some(cloth.energy_scale()));
            counted(|| {
                simulate_observed(
                    &cloth.system,
                    stepper.as_mut(),
                    &mut state,
                    &opts,
                    &mut |_, s, seen| {
                        black_box(ledger.observe_with(
                            &cloth.system,
                            s,
                            seen.energy,
                            seen.damping_power,
                        ));
                    },
                )
                .unwrap()
            })
            .0
        };
        assert_eq!(count(10), count(500), "{method}");
    }
}

/// The spring kernels split across two threads: symplectic Euler, velocity Verlet and rk4 on
/// cloth-64 (above the kernels' parallel threshold) inside one rayon pool of 2 threads, as
/// `timestep run --threads 2` runs them. Both workers count (`counted` fails if the other
/// worker allocates).
#[cfg(feature = "parallel")]
fn spring_kernels_on_two_threads() {
    let cloth = builtin("cloth-64").unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    pool.broadcast(|_| ());
    for name in ["symplectic-euler", "velocity-verlet", "rk4"] {
        let mut stepper = by_name(name).unwrap().init(&cloth.system).unwrap();
        let mut state = cloth.initial.clone();
        let (n, _) =
            pool.install(|| warm_steps(stepper.as_mut(), &cloth.system, &mut state, 5e-5, 10));
        assert_eq!(
            n, 0,
            "{name} on cloth-64, 2 threads: {n} allocations in 10 steps"
        );
    }
}

#[test]
fn no_path_users_hit_allocates_after_set_up() {
    wait_until_quiet();
    positive_controls();
    let cloth = builtin("cloth-16").unwrap();
    let pendulum = builtin("pendulum").unwrap();
    every_method_with_its_defaults(&cloth);
    position_based_options(&cloth);
    xpbd_split_across_two_threads();
    every_tangent_mode(&cloth, &pendulum);
    retried_half_steps(&pendulum);
    cholesky_fallback();
    bdf2_restart(&cloth);
    shortened_last_step(&cloth);
    simulate_allocates_only_at_set_up(&cloth);
    observed_ledger_run_allocates_only_at_set_up(&cloth);
    #[cfg(feature = "parallel")]
    spring_kernels_on_two_threads();
}
