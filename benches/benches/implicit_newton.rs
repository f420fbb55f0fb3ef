//! Newton-based implicit steps by linear-solver choice (full Newton, modified Newton `direct`,
//! `mixed`, `lagged`): mean cost per step over 60 steps from rest, refreshes included, on
//! `cloth-64` (backward Euler and BDF2 at 1/60 s, implicit midpoint at 1/120 s) and on a
//! nearly static cloth (`cloth-16` after 4 s, still swinging slowly) and a static one
//! (`cloth-16` settled below 1e-6 m/s, `newton-step-settled`); plus the unit costs of the split
//! (assembly, factorization, solve, residual) on `cloth-64`.
//!
//! Filter with criterion's name filter, e.g.
//! `cargo bench -p timestep-benches --bench implicit_newton -- newton-step/backward-euler`.
//! Each run prints the counts per step (factorizations, refreshes, linear iterations) to stderr.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use std::time::{Duration, Instant};
use timestep_benches::scene;
use timestep_integrators::{
    BackwardEuler, Bdf2, EvalStats, ImplicitMidpoint, ImplicitOptions, Integrator,
    LinearSolverChoice, LinearizedBackwardEuler, Stepper, TangentAssembler, TangentMode,
};
use timestep_model::{State, System};
use timestep_newton::{FactorPrecision, LinearSolver, MatrixKind};

const STEPS: usize = 60;

const CHOICES: [(&str, LinearSolverChoice); 4] = [
    ("full-newton", LinearSolverChoice::FullNewton),
    ("direct", LinearSolverChoice::Direct),
    ("mixed", LinearSolverChoice::Mixed),
    ("lagged", LinearSolverChoice::Lagged),
];

fn method(name: &str, linear_solver: LinearSolverChoice) -> Box<dyn Integrator> {
    let options = ImplicitOptions {
        linear_solver,
        ..ImplicitOptions::default()
    };
    match name {
        "backward-euler" => Box::new(BackwardEuler { options }),
        "bdf2" => Box::new(Bdf2 { options }),
        "implicit-midpoint" => Box::new(ImplicitMidpoint { options }),
        other => panic!("not a Newton method: {other}"),
    }
}

/// `STEPS` steps of `dt` from `start` (untimed reset first); returns the elapsed time.
fn run(stepper: &mut dyn Stepper, system: &System, start: &State, dt: f64) -> Duration {
    let mut state = start.clone();
    stepper.reset();
    let t0 = Instant::now();
    for _ in 0..STEPS {
        stepper
            .step(system, &mut state, dt)
            .unwrap_or_else(|e| panic!("benchmark step failed: {e}"));
    }
    t0.elapsed()
}

/// Prints the counts per step of one 60-step run (`before` and `after` it).
fn print_counts(what: &str, before: &EvalStats, after: &EvalStats) {
    let per = |a: u64, b: u64| (a - b) as f64 / STEPS as f64;
    eprintln!(
        "{what}: per step {:.2} newton iterations, {:.2} factorizations ({:.2} refreshes), \
         {:.2} linear iterations, {:.2} residuals, {} halvings",
        per(after.newton_iterations, before.newton_iterations),
        per(after.factorizations, before.factorizations),
        per(after.refactorizations, before.refactorizations),
        per(after.linear_iterations, before.linear_iterations),
        per(after.force_evals, before.force_evals),
        after.rejected_steps - before.rejected_steps,
    );
}

/// Benchmarks each method with its choices on `scene_name` from `start`, as mean time per
/// step of a 60-step run (flat sampling: 10 runs per benchmark).
fn bench_choices(
    c: &mut Criterion,
    group: &str,
    scene_name: &str,
    start: &State,
    dt: f64,
    plan: &[(&str, &[(&str, LinearSolverChoice)])],
) {
    let sc = scene(scene_name);
    let system = &sc.system;
    let mut g = c.benchmark_group(group);
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(1));
    for &(m, choices) in plan {
        let dt = if m == "implicit-midpoint" {
            0.5 * dt
        } else {
            dt
        };
        for &(label, choice) in choices {
            let mut stepper = method(m, choice).init(system).expect("set-up");
            let mut printed = false;
            g.bench_function(BenchmarkId::new(format!("{m}/{label}"), scene_name), |b| {
                b.iter_custom(|iters| {
                    let mut total = Duration::ZERO;
                    for _ in 0..iters {
                        let before = stepper.stats();
                        total += run(stepper.as_mut(), system, start, dt);
                        if !printed {
                            printed = true;
                            print_counts(
                                &format!("{group} {m} {label} {scene_name} dt {dt:.5}"),
                                &before,
                                &stepper.stats(),
                            );
                        }
                    }
                    total / STEPS as u32
                })
            });
        }
    }
    g.finish();
}

/// Mean per step over 60 steps from rest on cloth-64 (implicit midpoint at half the step).
fn cloth64_from_rest(c: &mut Criterion) {
    let sc = scene("cloth-64");
    let reuse = &CHOICES[1..3];
    let plan: [(&str, &[(&str, LinearSolverChoice)]); 3] = [
        ("backward-euler", &CHOICES),
        ("bdf2", reuse),
        ("implicit-midpoint", reuse),
    ];
    bench_choices(c, "newton-step", "cloth-64", &sc.initial, 1.0 / 60.0, &plan);
}

/// The nearly static case: cloth-16 after 4 s of backward Euler at 1/20 s (it has come to
/// rest: the largest speed is printed).
fn cloth16_at_rest(c: &mut Criterion) {
    let sc = scene("cloth-16");
    let stepper = method("backward-euler", LinearSolverChoice::Direct);
    let rest = settle(&sc, stepper.as_ref(), 80, 0.05, "at rest");
    bench_every_choice(c, "newton-step-at-rest", &rest);
}

/// The static case: cloth-16 brought to rest by 400 linearized backward Euler steps of 0.1 s
/// (every particle below 1e-6 m/s; the largest speed is printed), where a held factorization
/// stays exact.
fn cloth16_settled(c: &mut Criterion) {
    let sc = scene("cloth-16");
    let rest = settle(
        &sc,
        &LinearizedBackwardEuler::default(),
        400,
        0.1,
        "settled",
    );
    bench_every_choice(c, "newton-step-settled", &rest);
}

/// `sc`'s initial state after `steps` steps of `dt` with `integrator`; prints its largest speed.
fn settle(
    sc: &timestep_scenes::Scene,
    integrator: &dyn Integrator,
    steps: usize,
    dt: f64,
    what: &str,
) -> State {
    let mut stepper = integrator.init(&sc.system).expect("set-up");
    let mut rest = sc.initial.clone();
    for _ in 0..steps {
        stepper.step(&sc.system, &mut rest, dt).expect("settling");
    }
    let vmax = rest.v.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    eprintln!("cloth-16 {what}: t {:.2} s, max |v| {vmax:.2e} m/s", rest.t);
    rest
}

/// Every Newton method with every linear-solver choice on cloth-16 from `rest`.
fn bench_every_choice(c: &mut Criterion, group: &str, rest: &State) {
    let plan: [(&str, &[(&str, LinearSolverChoice)]); 3] = [
        ("backward-euler", &CHOICES),
        ("bdf2", &CHOICES),
        ("implicit-midpoint", &CHOICES),
    ];
    bench_choices(c, group, "cloth-16", rest, 1.0 / 60.0, &plan);
}

/// Unit costs on cloth-64 (symmetric tangent of backward Euler at 1/60 s, after 5 steps).
fn unit_costs(c: &mut Criterion) {
    let dt = 1.0 / 60.0;
    let sc = scene("cloth-64");
    let system = &sc.system;
    let mut stepper = method("backward-euler", LinearSolverChoice::Direct)
        .init(system)
        .expect("set-up");
    let mut state = sc.initial.clone();
    for _ in 0..5 {
        stepper.step(system, &mut state, dt).expect("warm-up");
    }
    let asm = TangentAssembler::new(system, TangentMode::Symmetric).expect("assembler");
    let mut values = vec![0.0; asm.pattern().nnz()];
    let mut f = vec![0.0; system.dof()];
    // Assembled once here too: the benchmarks below may be filtered out.
    asm.assemble(
        system,
        &state.x,
        &state.v,
        state.t,
        dt,
        dt * dt,
        &mut values,
        None,
    );
    let mut g = c.benchmark_group("newton-unit-costs");
    g.sample_size(10).measurement_time(Duration::from_secs(4));
    g.bench_function(BenchmarkId::new("assembly", "cloth-64"), |b| {
        b.iter(|| {
            asm.assemble(
                system,
                &state.x,
                &state.v,
                state.t,
                dt,
                dt * dt,
                &mut values,
                None,
            )
        })
    });
    g.bench_function(BenchmarkId::new("residual", "cloth-64"), |b| {
        b.iter(|| system.forces_at(&state.x, &state.v, state.t, &mut f))
    });
    for (label, precision) in [
        ("f64", FactorPrecision::Double),
        ("mixed", FactorPrecision::Mixed),
    ] {
        let mut solver = LinearSolver::new(asm.pattern(), MatrixKind::SymmetricPositiveDefinite)
            .expect("symbolic");
        solver.set_precision(precision);
        let kind = solver.factorize(&values).expect("factorize");
        eprintln!(
            "cloth-64 {label}: {kind:?}, f32 factor {}",
            solver.factor_is_f32()
        );
        g.bench_function(
            BenchmarkId::new(format!("factorization-{label}"), "cloth-64"),
            |b| b.iter(|| solver.factorize(&values).expect("factorize")),
        );
        let mut rhs = vec![1.0; asm.dim()];
        g.bench_function(
            BenchmarkId::new(format!("solve-{label}"), "cloth-64"),
            |b| {
                b.iter(|| {
                    rhs.fill(1.0);
                    solver.solve_in_place(&mut rhs).expect("solve")
                })
            },
        );
    }
    g.finish();
}

criterion_group!(
    benches,
    unit_costs,
    cloth16_at_rest,
    cloth16_settled,
    cloth64_from_rest
);
criterion_main!(benches);
