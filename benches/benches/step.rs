//! `step/{method}/{scene}`: one step of each method on chain-64 and cloth-16 ... cloth-128
//! (`timestep_benches::groups::step`, which says what is skipped and why).
//!
//! `kernels/*`: the damped spring force of cloth-64 (23,938 springs) and a symplectic Euler
//! step on it, through timestep-kernels' gather in rayon pools of 1 and 2 threads, side by
//! side with the scatter loop the model ran before (docs/benchmarks.md, "Kernels: spring
//! forces"), and the springs' potential energy (the pass of every run's energy test) and
//! damping forces (the energy ledger's) beside their plain loops. `KERNELS_ONLY=1` skips the `step` group.
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use timestep_benches::groups::step;
use timestep_benches::harness::{bench_group, scenes};
use timestep_benches::{bench_pool, scene, time_steps, warmed_stepper};
use timestep_kernels::{
    add_damping_forces_plain, damped_terms, gather_recomputing, potential_energy_plain, scatter,
    DampedSpringKernel, SpringArrays, SpringIncidence,
};
use timestep_model::{DampedSpringForce, Force, ForceKind, Gravity, ModelError, Snapshot, System};

fn step_cost(c: &mut Criterion) {
    if std::env::var_os("KERNELS_ONLY").is_none() {
        bench_group(c, step::group(&scenes(&step::SCENES)));
    }
}

/// The damped springs as the model evaluated them before the kernels: one scatter pass.
struct ScatterSprings(SpringArrays);

impl Force for ScatterSprings {
    fn name(&self) -> &'static str {
        "scatter-springs"
    }

    fn validate(&self, _n: usize) -> Result<(), ModelError> {
        Ok(())
    }

    fn add_forces(&self, s: &Snapshot, f: &mut [f64]) {
        scatter(&self.0, s.x, s.v, f);
    }

    fn add_forces_potential_and_power(&self, s: &Snapshot, f: &mut [f64]) -> (f64, Option<f64>) {
        let (u, p) = scatter(&self.0, s.x, s.v, f);
        (u, Some(p))
    }

    fn depends_on_velocity(&self) -> bool {
        true
    }

    fn kind(&self) -> ForceKind {
        ForceKind::Other
    }
}

/// Step of the symplectic Euler cases (s): stable on cloth-64 (limit about 2e-4 s).
const DT: f64 = 5e-5;

/// The bound's loop: per spring the loads of two ends' positions and velocities and the
/// parameters, one square root and one division (`damped_terms`), one value stored.
fn bound_loop(a: &SpringArrays, x: &[f64], v: &[f64], out: &mut [f64]) {
    for (s, o) in out.iter_mut().enumerate() {
        let (i, j) = (3 * a.i[s] as usize, 3 * a.j[s] as usize);
        let d = [x[i] - x[j], x[i + 1] - x[j + 1], x[i + 2] - x[j + 2]];
        let vr = [v[i] - v[j], v[i + 1] - v[j + 1], v[i + 2] - v[j + 2]];
        *o = damped_terms(d, vr, a.k[s], a.rest_length[s], a.c[s]).0;
    }
}

fn spring_kernels(c: &mut Criterion) {
    let sc = scene("cloth-64");
    let (_, warm) = warmed_stepper(&sc, "symplectic-euler", DT, 20);
    let force = DampedSpringForce::fuse(&sc.springs, &damper_list(&sc)).expect("fused springs");
    let arrays = force.spring_arrays();
    let n = sc.system.particle_count();
    let kernel = DampedSpringKernel::new(arrays.clone(), n);
    let incidence = SpringIncidence::new(&arrays, n);
    let (x, v) = (&warm.x, &warm.v);
    let mut f = vec![0.0; 3 * n];
    let mut g = c.benchmark_group("kernels");
    g.sample_size(30);
    let mut out = vec![0.0; arrays.len()];
    g.bench_function("force/bound-loop", |b| {
        b.iter(|| bound_loop(&arrays, x, v, black_box(&mut out)))
    });
    g.bench_function("force/scatter", |b| {
        b.iter(|| black_box(scatter(&arrays, x, v, black_box(&mut f))))
    });
    g.bench_function("force/gather-recomputing", |b| {
        b.iter(|| gather_recomputing(&arrays, &incidence, x, v, black_box(&mut f)))
    });
    g.bench_function("energy/plain", |b| {
        b.iter(|| black_box(potential_energy_plain(&arrays, black_box(x))))
    });
    g.bench_function("energy/kernel", |b| {
        b.iter(|| black_box(kernel.potential_energy(black_box(x))))
    });
    g.bench_function("damping/plain", |b| {
        b.iter(|| add_damping_forces_plain(&arrays, x, v, black_box(&mut f)))
    });
    g.bench_function("damping/kernel", |b| {
        b.iter(|| kernel.add_damping_forces(x, v, black_box(&mut f)))
    });
    for threads in [1, 2] {
        let p = bench_pool(threads);
        g.bench_function(format!("force/gather/{threads}-threads"), |b| {
            b.iter(|| p.install(|| black_box(kernel.add_forces_energy_and_power(x, v, &mut f))))
        });
    }
    // Symplectic Euler steps: the scene's system (the kernel) and the scatter loop's.
    let mut scatter_system = System::new(sc.system.particles().clone());
    scatter_system
        .add_force(ScatterSprings(arrays.clone()))
        .unwrap();
    scatter_system
        .add_force(Gravity::new(sc.gravity().expect("cloth has gravity")))
        .unwrap();
    let cases: [(&str, &System, usize); 3] = [
        ("step/symplectic-euler-scatter/1-thread", &scatter_system, 1),
        ("step/symplectic-euler/1-thread", &sc.system, 1),
        ("step/symplectic-euler/2-threads", &sc.system, 2),
    ];
    for (id, system, threads) in cases {
        let p = bench_pool(threads);
        let (mut stepper, start) = warmed_stepper(&sc, "symplectic-euler", DT, 20);
        let (mut state, mut taken) = (start.clone(), 0);
        g.bench_function(id, |b| {
            b.iter_custom(|iters| {
                p.install(|| {
                    time_steps(
                        stepper.as_mut(),
                        system,
                        &start,
                        &mut state,
                        &mut taken,
                        DT,
                        iters,
                    )
                })
            })
        });
    }
    g.finish();
}

/// The scene's dampers.
fn damper_list(sc: &timestep_scenes::Scene) -> Vec<timestep_model::DampedPair> {
    sc.forces
        .iter()
        .find_map(|f| match f {
            timestep_scenes::ForceSpec::DampedSprings(d) => Some(d.clone()),
            _ => None,
        })
        .unwrap_or_default()
}

criterion_group!(benches, step_cost, spring_kernels);
criterion_main!(benches);
