//! The linear-solver side of the implicit steps: lower-triangle assembly equals the lower
//! triangle of the full assembly; the one-pass pair path equals the block-by-block one;
//! linearized backward Euler with mixed precision follows the
//! `f64` trajectory and stays stable on cloth-64 at 1/60 s; two threads give the same bits;
//! lagged steps keep one factorization on a cloth at rest, back off on a falling one, and
//! follow the fresh trajectory on both.

mod common;
use timestep_integrators::{
    EvalStats, Integrator, LinearizedBackwardEuler, TangentAssembler, TangentMode,
    LAGGED_CG_TOLERANCE, LAGGED_MAX_BACKOFF,
};
use timestep_model::{
    Force, JacobianSink, Matrix3, ModelError, Snapshot, SpringForce, State, System, Wrt,
};
use timestep_newton::FactorPrecision;
use timestep_scenes::builtin;

const DT: f64 = 1.0 / 60.0;
/// Steps and step size that bring cloth-16 to rest (below 1e-6 m/s).
const SETTLING_STEPS: usize = 400;
const SETTLING_DT: f64 = 0.1;

/// `steps` steps of `method` on `scene` from its initial state.
fn run(scene: &str, method: &LinearizedBackwardEuler, steps: usize) -> (State, u64) {
    let sc = builtin(scene).unwrap();
    let mut stepper = method.init(&sc.system).unwrap();
    let mut state = sc.initial.clone();
    for _ in 0..steps {
        stepper.step(&sc.system, &mut state, DT).unwrap();
    }
    (state, stepper.stats().rejected_steps)
}

/// `steps` steps of `method` from `state`; the final state and the stepper's counts.
fn run_from(
    sc_name: &str,
    state: &State,
    method: &LinearizedBackwardEuler,
    steps: usize,
) -> (State, EvalStats) {
    let sc = builtin(sc_name).unwrap();
    let mut stepper = method.init(&sc.system).unwrap();
    let mut state = state.clone();
    for _ in 0..steps {
        stepper.step(&sc.system, &mut state, DT).unwrap();
    }
    (state, stepper.stats())
}

/// Largest position difference of two states.
fn max_position_difference(a: &State, b: &State) -> f64 {
    a.x.iter()
        .zip(&b.x)
        .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()))
}

#[test]
fn lagged_steps_keep_one_factorization_on_a_cloth_at_rest() {
    let sc = builtin("cloth-16").unwrap();
    let rest = common::settled(&sc.system, &sc.initial, SETTLING_STEPS, SETTLING_DT);
    let speed = rest.v.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(
        speed < 1e-6,
        "not at rest: a particle moves at {speed:e} m/s"
    );
    for precision in [FactorPrecision::Double, FactorPrecision::Mixed] {
        let method = |lagged| LinearizedBackwardEuler {
            precision,
            lagged,
            ..Default::default()
        };
        let (fresh, fresh_stats) = run_from("cloth-16", &rest, &method(false), 60);
        let (lagged, lagged_stats) = run_from("cloth-16", &rest, &method(true), 60);
        assert_eq!(fresh_stats.factorizations, 60, "{precision:?}");
        // The first step factorizes; every later one converges by CG on that factor.
        assert_eq!(
            (lagged_stats.factorizations, lagged_stats.refactorizations),
            (1, 0),
            "{precision:?}: {lagged_stats:?}"
        );
        let diff = max_position_difference(&fresh, &lagged);
        assert!(
            diff < 1e-12,
            "{precision:?}: positions differ by {diff:e} m"
        );
        let dv = fresh
            .v
            .iter()
            .zip(&lagged.v)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(dv < 1e-10, "{precision:?}: velocities differ by {dv:e} m/s");
    }
}

#[test]
fn lagged_steps_back_off_on_a_falling_cloth_and_follow_the_fresh_trajectory() {
    let sc = builtin("cloth-16").unwrap();
    let steps = 60;
    let method = |lagged| LinearizedBackwardEuler {
        precision: FactorPrecision::Double,
        lagged,
        ..Default::default()
    };
    let (fresh, _) = run_from("cloth-16", &sc.initial, &method(false), steps);
    let (lagged, stats) = run_from("cloth-16", &sc.initial, &method(true), steps);
    // After m failed tries in a row the next 2^m - 1 steps factorize without trying, so a
    // scene on which CG always fails tries at steps 2, 4, 8, 16, 32, ...: log2(steps) tries.
    let bound = (steps as f64).log2().ceil() as u64;
    assert!(
        stats.refactorizations <= bound,
        "{} failed CG tries in {steps} steps (bound {bound}, back-off up to 2^{LAGGED_MAX_BACKOFF})",
        stats.refactorizations
    );
    assert!(
        stats.refactorizations > 0,
        "CG never failed on a falling cloth"
    );
    // Each converged CG solve has a relative residual of at most LAGGED_CG_TOLERANCE.
    let diff = max_position_difference(&fresh, &lagged);
    assert!(
        diff < 1e3 * LAGGED_CG_TOLERANCE,
        "positions differ by {diff:e} m"
    );
}

#[test]
fn lower_assembly_is_the_lower_triangle_of_the_full_one() {
    let sc = builtin("cloth-16").unwrap();
    // A deformed, moving state: a few steps into the fall.
    let (state, _) = run("cloth-16", &LinearizedBackwardEuler::default(), 10);
    let symmetric_exact = sc.system.jacobian_is_symmetric();
    for mode in [
        TangentMode::Definite,
        TangentMode::Symmetric,
        TangentMode::Exact,
    ] {
        if mode == TangentMode::Exact && !symmetric_exact {
            continue;
        }
        let asm = TangentAssembler::new(&sc.system, mode).unwrap();
        let p = asm.pattern();
        let mut full = vec![0.0; p.nnz()];
        let mut lower = vec![7.0; p.nnz()]; // the upper slots must stay untouched
        let (mut kv_full, mut kv_lower) = (vec![0.0; sc.system.dof()], vec![0.0; sc.system.dof()]);
        let (x, v, t) = (&state.x, &state.v, state.t);
        asm.assemble(
            &sc.system,
            x,
            v,
            t,
            DT,
            DT * DT,
            &mut full,
            Some((v, &mut kv_full)),
        );
        asm.assemble_lower(
            &sc.system,
            x,
            v,
            t,
            DT,
            DT * DT,
            &mut lower,
            Some((v, &mut kv_lower)),
        );
        assert_eq!(kv_full, kv_lower, "{mode:?}: K v");
        let mut upper_entries = 0;
        for j in 0..p.dim() {
            for s in p.col_ptr()[j]..p.col_ptr()[j + 1] {
                let i = p.row_idx()[s];
                if i >= j {
                    let tol = 1e-14 * full[s].abs().max(1.0);
                    assert!((lower[s] - full[s]).abs() <= tol, "{mode:?} ({i}, {j})");
                } else {
                    assert_eq!(lower[s], 7.0, "{mode:?}: upper slot ({i}, {j}) written");
                    upper_entries += 1;
                }
            }
        }
        assert!(upper_entries > 0);
    }
}

/// Forwards only `add_block`, so `add_pair` takes the trait's default (four blocks).
struct BlocksOnlySink<'a>(&'a mut dyn JacobianSink);

impl JacobianSink for BlocksOnlySink<'_> {
    fn add_block(&mut self, wrt: Wrt, i: usize, j: usize, block: &Matrix3<f64>) {
        self.0.add_block(wrt, i, j, block);
    }
}

/// A force of another system, reporting its pairs through `add_pair` or, with
/// `blocks_only`, block by block.
struct Borrowed {
    force: &'static dyn Force,
    blocks_only: bool,
}

impl Borrowed {
    fn report(&self, sink: &mut dyn JacobianSink, f: impl Fn(&mut dyn JacobianSink)) {
        if self.blocks_only {
            f(&mut BlocksOnlySink(sink))
        } else {
            f(sink)
        }
    }
}

impl Force for Borrowed {
    fn name(&self) -> &'static str {
        self.force.name()
    }
    fn validate(&self, n: usize) -> Result<(), ModelError> {
        self.force.validate(n)
    }
    fn add_forces(&self, s: &Snapshot, f: &mut [f64]) {
        self.force.add_forces(s, f)
    }
    fn add_jacobian(&self, s: &Snapshot, sink: &mut dyn JacobianSink) {
        self.report(sink, |k| self.force.add_jacobian(s, k))
    }
    fn add_definite_jacobian(&self, s: &Snapshot, sink: &mut dyn JacobianSink) {
        self.report(sink, |k| self.force.add_definite_jacobian(s, k))
    }
    fn jacobian_is_symmetric(&self) -> bool {
        self.force.jacobian_is_symmetric()
    }
}

/// The assembler's one-pass `add_pair` (springs, spring damping) writes what the four
/// separate blocks wrote: every mode, full and lower, `K v`, pinned corners included.
#[test]
fn pair_assembly_equals_block_by_block_assembly() {
    let sc: &'static _ = Box::leak(Box::new(builtin("cloth-16").unwrap()));
    let (state, _) = run("cloth-16", &LinearizedBackwardEuler::default(), 10);
    let (x, v, t) = (&state.x, &state.v, state.t);
    // All forces (asymmetric exact tangent), then the springs and gravity only (symmetric):
    // the cloth's damped springs are one fused force, so its springs are rebuilt undamped.
    let undamped: &'static dyn Force = Box::leak(Box::new(SpringForce::new(sc.springs.clone())));
    for keep_damping in [true, false] {
        let systems = [false, true].map(|blocks_only| {
            let mut system = System::new(sc.system.particles().clone());
            if !keep_damping {
                let force = undamped;
                system.add_force(Borrowed { force, blocks_only }).unwrap();
            }
            for force in sc.system.force_list() {
                if keep_damping || !force.depends_on_velocity() {
                    let force = force.as_ref();
                    system.add_force(Borrowed { force, blocks_only }).unwrap();
                }
            }
            system
        });
        let [pairs, blocks] = &systems;
        for mode in [
            TangentMode::Definite,
            TangentMode::Symmetric,
            TangentMode::Exact,
        ] {
            let symmetric = mode != TangentMode::Exact || !keep_damping;
            let a = TangentAssembler::new(pairs, mode).unwrap();
            let b = TangentAssembler::new(blocks, mode).unwrap();
            assert_eq!(a.pattern(), b.pattern(), "{mode:?}");
            for lower in [false, true] {
                if lower && !symmetric {
                    continue;
                }
                let nnz = a.pattern().nnz();
                let (mut va, mut vb) = (vec![7.0; nnz], vec![7.0; nnz]);
                let (mut ka, mut kb) = (vec![0.0; x.len()], vec![0.0; x.len()]);
                for (asm, sys, vals, kv) in [
                    (&a, pairs, &mut va, &mut ka),
                    (&b, blocks, &mut vb, &mut kb),
                ] {
                    if lower {
                        asm.assemble_lower(sys, x, v, t, DT, DT * DT, vals, Some((v, kv)));
                    } else {
                        asm.assemble(sys, x, v, t, DT, DT * DT, vals, Some((v, kv)));
                    }
                }
                let scale = va.iter().fold(1.0f64, |m, e| m.max(e.abs()));
                for (s, (ea, eb)) in va.iter().zip(&vb).enumerate() {
                    assert!(
                        (ea - eb).abs() <= 1e-14 * scale,
                        "{mode:?} lower {lower} damping {keep_damping}: slot {s}: {ea} vs {eb}"
                    );
                }
                let kscale = kb.iter().fold(1e-300f64, |m, e| m.max(e.abs()));
                for (ea, eb) in ka.iter().zip(&kb) {
                    assert!(
                        (ea - eb).abs() <= 1e-13 * kscale,
                        "{mode:?}: K v {ea} vs {eb}"
                    );
                }
            }
        }
    }
}

#[test]
fn mixed_precision_follows_the_f64_trajectory() {
    for scene in ["cloth-16", "cloth-32"] {
        let double = LinearizedBackwardEuler {
            precision: FactorPrecision::Double,
            ..Default::default()
        };
        let mixed = LinearizedBackwardEuler {
            precision: FactorPrecision::Mixed,
            ..Default::default()
        };
        let (a, _) = run(scene, &double, 30);
        let (b, _) = run(scene, &mixed, 30);
        let diff =
            a.x.iter()
                .zip(&b.x)
                .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(
            diff < 1e-9,
            "{scene}: positions differ by {diff:e} m after 30 steps"
        );
        assert!(a.x != b.x, "{scene}: the f32 factor was not used");
    }
}

#[test]
fn mixed_precision_stays_stable_on_cloth_64() {
    // 20 steps from rest at 1/60 s: no halved step, and the f64 trajectory to 1e-8 m (kept
    // short for the dev profile; the 60-step runs are the benchmarks). Every step factors in
    // f32 and none falls back to f64 (docs/newton.md: "no f64 fallback" on cloth-64), so a
    // silent f64 factorization fails here, not only a visible one.
    let mixed = LinearizedBackwardEuler {
        precision: FactorPrecision::Mixed,
        ..Default::default()
    };
    let double = LinearizedBackwardEuler {
        precision: FactorPrecision::Double,
        ..Default::default()
    };
    let sc = builtin("cloth-64").unwrap();
    let (a, stats_a) = run_from("cloth-64", &sc.initial, &double, 20);
    let (b, stats_b) = run_from("cloth-64", &sc.initial, &mixed, 20);
    assert_eq!((stats_a.rejected_steps, stats_b.rejected_steps), (0, 0));
    assert_eq!(stats_a.mixed_factorizations, 0, "{stats_a:?}");
    assert_eq!(
        (
            stats_b.factorizations,
            stats_b.mixed_factorizations,
            stats_b.f64_fallbacks
        ),
        (20, 20, 0),
        "not every step factored in f32: {stats_b:?}"
    );
    assert!(
        stats_b.linear_iterations > 0,
        "no refinement step: {stats_b:?}"
    );
    assert!(a.x != b.x, "the mixed run gave the f64 run's bits");
    let diff =
        a.x.iter()
            .zip(&b.x)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
    assert!(diff < 1e-8, "positions differ by {diff:e} m");
}

/// Only with threads compiled in (the `parallel` feature, which the crate's own dev-dependency
/// turns on for `cargo test -p timestep-integrators` and the benches crate for `cargo test
/// --workspace`); without it both runs would be sequential and the test vacuous.
/// Whole trajectories: every state of a 30-step run (0.5 s) from the initial state, compared
/// step by step.
#[cfg(feature = "parallel")]
#[test]
fn two_threads_give_the_same_bits_on_cloth_64() {
    let sc = builtin("cloth-64").unwrap();
    for precision in [FactorPrecision::Double, FactorPrecision::Mixed] {
        let trajectory = |threads| {
            let method = LinearizedBackwardEuler {
                precision,
                threads,
                ..Default::default()
            };
            let mut stepper = method.init(&sc.system).unwrap();
            let mut state = sc.initial.clone();
            let mut states = Vec::with_capacity(30);
            for _ in 0..30 {
                stepper.step(&sc.system, &mut state, DT).unwrap();
                states.push(state.clone());
            }
            states
        };
        let (a, b) = (trajectory(1), trajectory(2));
        for (k, (p, q)) in a.iter().zip(&b).enumerate() {
            assert!(
                p.x == q.x && p.v == q.v,
                "{precision:?}: 1 and 2 threads differ at step {}",
                k + 1
            );
        }
    }
}
