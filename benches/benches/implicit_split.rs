//! Backward Euler and linearized backward Euler, one step on cloth-32 and cloth-64 at
//! dt = 1/60 s, and the split of a linearized step: assembly (forces + matrix), symbolic
//! analysis, numeric factorization, solve.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::time::Duration;
use timestep_benches::{block_by_block, scene, time_steps, warmed, warmed_stepper};
use timestep_integrators::{
    by_name_configured, Integrator, LinearizedBackwardEuler, MethodSettings, TangentAssembler,
    TangentMode,
};
use timestep_model::System;
use timestep_newton::{FactorPrecision, LinearSolver, MatrixKind, Ordering};

const DT: f64 = 1.0 / 60.0;

/// Criterion timing of steps of `stepper` from `start` (restarting every 50 steps).
fn bench_steps(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: BenchmarkId,
    sc: &timestep_scenes::Scene,
    mut stepper: Box<dyn timestep_integrators::Stepper>,
    start: timestep_model::State,
) {
    let (mut state, mut taken) = (start.clone(), 0);
    group.bench_function(id, |b| {
        b.iter_custom(|iters| {
            time_steps(
                stepper.as_mut(),
                &sc.system,
                &start,
                &mut state,
                &mut taken,
                DT,
                iters,
            )
        })
    });
}

fn implicit_steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("implicit-step");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5));
    for name in ["cloth-32", "cloth-64"] {
        let sc = scene(name);
        for method in ["linearized-backward-euler", "backward-euler"] {
            let (stepper, start) = warmed_stepper(&sc, method, DT, 1);
            bench_steps(
                &mut group,
                BenchmarkId::new(method, name),
                &sc,
                stepper,
                start,
            );
        }
        // `run --threads 2`: the factorizations on two threads (the same bits).
        let two = MethodSettings {
            threads: Some(2),
            ..Default::default()
        };
        let method = by_name_configured("backward-euler", &two).expect("backward-euler");
        let (stepper, start) = warmed(&sc, method.as_ref(), DT, 1);
        bench_steps(
            &mut group,
            BenchmarkId::new("backward-euler-2t", name),
            &sc,
            stepper,
            start,
        );
    }
    group.finish();
}

fn linearized_split(c: &mut Criterion) {
    let mut group = c.benchmark_group("linearized-split");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4));
    for name in ["cloth-32", "cloth-64"] {
        let sc = scene(name);
        let (_, state) = warmed_stepper(&sc, "linearized-backward-euler", DT, 5);
        let system = &sc.system;
        let asm = TangentAssembler::new(system, timestep_integrators::TangentMode::Definite)
            .expect("assembler");
        let mut values = vec![0.0; asm.pattern().nnz()];
        let mut f = vec![0.0; system.dof()];
        let mut kv = vec![0.0; system.dof()];
        let assemble = |values: &mut [f64], f: &mut [f64], kv: &mut [f64]| {
            system.forces_at(&state.x, &state.v, state.t, f);
            kv.fill(0.0);
            asm.assemble(
                system,
                &state.x,
                &state.v,
                state.t,
                DT,
                DT * DT,
                values,
                Some((&state.v, kv)),
            );
        };
        assemble(&mut values, &mut f, &mut kv);
        let kind = MatrixKind::SymmetricPositiveDefinite;
        let mut solver = LinearSolver::new(asm.pattern(), kind).expect("symbolic");
        solver.factorize(&values).expect("factorize");
        eprintln!(
            "{name}: unknowns {}, nnz {}, factorization {:?}, factor flops {:.3e}",
            asm.dim(),
            asm.pattern().nnz(),
            solver.last_factorization(),
            solver.factor_flops()
        );
        group.bench_function(BenchmarkId::new("assembly", name), |b| {
            b.iter(|| assemble(&mut values, &mut f, &mut kv))
        });
        group.bench_function(BenchmarkId::new("symbolic", name), |b| {
            b.iter(|| LinearSolver::new(asm.pattern(), kind).expect("symbolic"))
        });
        group.bench_function(BenchmarkId::new("factorization", name), |b| {
            b.iter(|| solver.factorize(&values).expect("factorize"))
        });
        let mut rhs = vec![1.0; asm.dim()];
        group.bench_function(BenchmarkId::new("solve", name), |b| {
            b.iter(|| {
                rhs.fill(1.0);
                solver.solve_in_place(&mut rhs).expect("solve")
            })
        });
    }
    group.finish();
}

/// The solver variants of the linear-solver work (issue 10): precision x threads.
const VARIANTS: [(&str, FactorPrecision, usize); 4] = [
    ("double-1t", FactorPrecision::Double, 1),
    ("mixed-1t", FactorPrecision::Mixed, 1),
    ("double-2t", FactorPrecision::Double, 2),
    ("mixed-2t", FactorPrecision::Mixed, 2),
];

/// One linearized backward Euler step per variant on cloth-64 and cloth-128 (from the state
/// after one step, restarting every 50 steps: `time_steps`).
fn linearized_variants(c: &mut Criterion) {
    let mut group = c.benchmark_group("linearized-step");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(6));
    for name in ["cloth-64", "cloth-128"] {
        let sc = scene(name);
        for (label, precision, threads) in VARIANTS {
            let method = LinearizedBackwardEuler {
                precision,
                threads,
                ..Default::default()
            };
            let mut stepper = method.init(&sc.system).expect("init");
            let mut start = sc.initial.clone();
            stepper.step(&sc.system, &mut start, DT).expect("warm-up");
            bench_steps(
                &mut group,
                BenchmarkId::new(label, name),
                &sc,
                stepper,
                start,
            );
        }
    }
    group.finish();
}

/// The parts of a linearized step per variant: lower-triangle assembly, factorization, solve
/// (with refinement for mixed), and the set-up (pattern + symbolic analysis).
fn linear_split(c: &mut Criterion) {
    let mut group = c.benchmark_group("linear-split");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4));
    for name in ["cloth-64", "cloth-128"] {
        // Leaked: the block-by-block view of its forces borrows them for the process.
        let sc: &'static _ = Box::leak(Box::new(scene(name)));
        let (_, state) = warmed_stepper(sc, "linearized-backward-euler", DT, 5);
        let system = &sc.system;
        let asm = TangentAssembler::new(system, TangentMode::Definite).expect("assembler");
        let mut values = vec![0.0; asm.pattern().nnz()];
        let mut f = vec![0.0; system.dof()];
        let mut kv = vec![0.0; system.dof()];
        let mut assemble = |system: &System, asm: &TangentAssembler, values: &mut [f64]| {
            system.forces_at(&state.x, &state.v, state.t, &mut f);
            kv.fill(0.0);
            asm.assemble_lower(
                system,
                &state.x,
                &state.v,
                state.t,
                DT,
                DT * DT,
                values,
                Some((&state.v, &mut kv)),
            );
        };
        assemble(system, &asm, &mut values);
        group.bench_function(BenchmarkId::new("assembly-lower", name), |b| {
            b.iter(|| assemble(system, &asm, &mut values))
        });
        // The same forces reporting each pair as four blocks (the path before `add_pair`).
        let blocks = block_by_block(system);
        let blocks_asm = TangentAssembler::new(&blocks, TangentMode::Definite).expect("assembler");
        let mut blocks_values = vec![0.0; blocks_asm.pattern().nnz()];
        group.bench_function(
            BenchmarkId::new("assembly-lower-block-by-block", name),
            |b| b.iter(|| assemble(&blocks, &blocks_asm, &mut blocks_values)),
        );
        let kind = MatrixKind::SymmetricPositiveDefinite;
        group.bench_function(BenchmarkId::new("set-up", name), |b| {
            b.iter(|| {
                let asm = TangentAssembler::new(system, TangentMode::Definite).expect("assembler");
                LinearSolver::new(asm.pattern(), kind).expect("symbolic")
            })
        });
        for (label, precision, threads) in VARIANTS {
            let mut solver = LinearSolver::new(asm.pattern(), kind).expect("symbolic");
            solver.set_precision(precision);
            solver.set_threads(threads);
            solver.factorize(&values).expect("factorize");
            let mut rhs = vec![1.0; asm.dim()];
            solver.solve_in_place(&mut rhs).expect("solve");
            eprintln!(
                "{name} {label}: f32 factor {}, refinement steps per solve {}, fallbacks {}",
                solver.factor_is_f32(),
                solver.stats().linear_iterations,
                solver.stats().f64_fallbacks
            );
            group.bench_function(
                BenchmarkId::new(format!("factorization-{label}"), name),
                |b| b.iter(|| solver.factorize(&values).expect("factorize")),
            );
            group.bench_function(BenchmarkId::new(format!("solve-{label}"), name), |b| {
                b.iter(|| {
                    rhs.fill(1.0);
                    solver.solve_in_place(&mut rhs).expect("solve")
                })
            });
        }
    }
    group.finish();
}

/// AMD against geometric nested dissection of the rest positions: factor flops (printed) and
/// `f64` factorization time on cloth-32, -64 and -128.
fn orderings(c: &mut Criterion) {
    let mut group = c.benchmark_group("ordering");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4));
    for name in ["cloth-32", "cloth-64", "cloth-128"] {
        let sc = scene(name);
        let system = &sc.system;
        let asm = TangentAssembler::new(system, TangentMode::Definite).expect("assembler");
        let mut values = vec![0.0; asm.pattern().nnz()];
        let mut kv = vec![0.0; system.dof()];
        let s0 = &sc.initial;
        let v = (&s0.v[..], &mut kv[..]);
        asm.assemble_lower(
            system,
            &s0.x,
            &s0.v,
            s0.t,
            DT,
            DT * DT,
            &mut values,
            Some(v),
        );
        let mut rest = vec![0.0; asm.dim()];
        asm.gather(&s0.x, &mut rest);
        let coords: Vec<[f64; 3]> = (0..asm.dim())
            .map(|i| {
                let p = 3 * (i / 3);
                [rest[p], rest[p + 1], rest[p + 2]]
            })
            .collect();
        let kind = MatrixKind::SymmetricPositiveDefinite;
        for (label, ordering) in [
            ("amd", Ordering::Amd),
            ("nested-dissection", Ordering::NestedDissection(coords)),
        ] {
            let mut solver =
                LinearSolver::with_ordering(asm.pattern(), kind, &ordering).expect("symbolic");
            solver.factorize(&values).expect("factorize");
            eprintln!(
                "{name} {label}: factor flops {:.3e}",
                solver.cholesky_flops().unwrap_or(0.0)
            );
            group.bench_function(BenchmarkId::new(label, name), |b| {
                b.iter(|| solver.factorize(&values).expect("factorize"))
            });
        }
    }
    group.finish();
}

criterion_group!(
    benches,
    orderings,
    implicit_steps,
    linearized_split,
    linearized_variants,
    linear_split
);
criterion_main!(benches);
