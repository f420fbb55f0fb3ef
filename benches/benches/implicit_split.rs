//! Backward Euler and linearized backward Euler, one step on cloth-32 and cloth-64 at
//! dt = 1/60 s, and the split of a linearized step: assembly (forces + matrix), symbolic
//! analysis, numeric factorization, solve.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::time::Duration;
use timestep_benches::groups::step::step_body;
use timestep_benches::{scene, warmed_stepper};
use timestep_integrators::TangentAssembler;
use timestep_newton::{LinearSolver, MatrixKind};

const DT: f64 = 1.0 / 60.0;

fn implicit_steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("implicit-step");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(5));
    for name in ["cloth-32", "cloth-64"] {
        for method in ["linearized-backward-euler", "backward-euler"] {
            let mut body = step_body(name, method, DT, 1);
            group.bench_function(BenchmarkId::new(method, name), |b| b.iter_custom(&mut body));
        }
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

criterion_group!(benches, implicit_steps, linearized_split);
criterion_main!(benches);
