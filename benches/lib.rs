//! Shared set-up for the criterion benchmarks in `benches/benches/`.
//!
//! Run them with `cargo bench -p timestep-benches`; figures go to `docs/benchmarks.md`.
#![warn(missing_docs)]
pub mod case;
pub mod groups;
pub mod harness;
pub mod plain_loop;
pub mod scene_size;

use timestep_integrators::{by_name, Integrator, Stepper, TangentAssembler, TangentMode};
use timestep_model::State;
use timestep_scenes::{builtin, Scene};

/// A standard scene, panicking with the scene name if it cannot be built (benchmarks only).
pub fn scene(name: &str) -> Scene {
    builtin(name).unwrap_or_else(|e| panic!("scene {name}: {e}"))
}

/// A stepper for `method` on `scene` and a state after `warmup` steps of `dt`.
pub fn warmed_stepper(
    scene: &Scene,
    method: &str,
    dt: f64,
    warmup: usize,
) -> (Box<dyn Stepper>, State) {
    let integrator = by_name(method).unwrap_or_else(|e| panic!("{e}"));
    warmed(scene, integrator.as_ref(), dt, warmup)
}

/// [`warmed_stepper`] for a method built in code (e.g. with non-default options).
pub fn warmed(
    scene: &Scene,
    integrator: &dyn Integrator,
    dt: f64,
    warmup: usize,
) -> (Box<dyn Stepper>, State) {
    let method = integrator.info().name;
    let mut stepper = integrator
        .init(&scene.system)
        .unwrap_or_else(|e| panic!("{method} on {}: {e}", scene.name));
    let mut state = scene.initial.clone();
    for _ in 0..warmup {
        stepper
            .step(&scene.system, &mut state, dt)
            .unwrap_or_else(|e| panic!("{method} warm-up: {e}"));
    }
    (stepper, state)
}

/// Steps timed per restart: every `RESTART` steps the state goes back to the warm start
/// (outside the timing), so a run never drifts past where the method is stable.
pub const RESTART: usize = 50;

/// Time `iters` steps of `stepper` for criterion's `iter_custom`, restarting from `start`
/// every [`RESTART`] steps (the restart, and the history it drops, is not timed).
pub fn time_steps(
    stepper: &mut dyn Stepper,
    system: &timestep_model::System,
    start: &State,
    state: &mut State,
    taken: &mut usize,
    dt: f64,
    iters: u64,
) -> std::time::Duration {
    let mut total = std::time::Duration::ZERO;
    for _ in 0..iters {
        if taken.is_multiple_of(RESTART) {
            state.clone_from(start);
            stepper.reset();
        }
        let t0 = std::time::Instant::now();
        stepper
            .step(system, state, dt)
            .unwrap_or_else(|e| panic!("benchmark step failed: {e}"));
        total += t0.elapsed();
        *taken += 1;
    }
    total
}

/// A benchmark body timing single steps of `stepper` on `system` at `dt` from `start` (see
/// [`time_steps`]), every step inside `pool` when one is given.
pub fn stepping_body(
    system: timestep_model::System,
    mut stepper: Box<dyn Stepper>,
    start: State,
    dt: f64,
    pool: Option<rayon::ThreadPool>,
) -> case::Body {
    let (mut state, mut taken) = (start.clone(), 0);
    Box::new(move |iters| {
        let mut run = || {
            time_steps(
                stepper.as_mut(),
                &system,
                &start,
                &mut state,
                &mut taken,
                dt,
                iters,
            )
        };
        match &pool {
            Some(pool) => pool.install(run),
            None => run(),
        }
    })
}

/// A rayon pool of `threads` threads for a benchmark body.
pub fn bench_pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
}

/// A force of a leaked scene that reports its pairs block by block (four `add_block` calls
/// through the trait's default `add_pair`): the assembly path before `add_pair` existed, for
/// side-by-side measurement (docs/benchmarks.md, issue 10).
struct BlockByBlock(&'static dyn timestep_model::Force);

/// Forwards `add_block` only, so `add_pair` falls back to the four blocks.
struct BlocksOnlySink<'a>(&'a mut dyn timestep_model::JacobianSink);

impl timestep_model::JacobianSink for BlocksOnlySink<'_> {
    fn add_block(
        &mut self,
        wrt: timestep_model::Wrt,
        i: usize,
        j: usize,
        block: &timestep_model::Matrix3<f64>,
    ) {
        self.0.add_block(wrt, i, j, block);
    }
}

impl timestep_model::Force for BlockByBlock {
    fn name(&self) -> &'static str {
        self.0.name()
    }
    fn validate(&self, n: usize) -> Result<(), timestep_model::ModelError> {
        self.0.validate(n)
    }
    fn add_forces(&self, s: &timestep_model::Snapshot, f: &mut [f64]) {
        self.0.add_forces(s, f)
    }
    fn add_jacobian(
        &self,
        s: &timestep_model::Snapshot,
        sink: &mut dyn timestep_model::JacobianSink,
    ) {
        self.0.add_jacobian(s, &mut BlocksOnlySink(sink))
    }
    fn add_definite_jacobian(
        &self,
        s: &timestep_model::Snapshot,
        sink: &mut dyn timestep_model::JacobianSink,
    ) {
        self.0.add_definite_jacobian(s, &mut BlocksOnlySink(sink))
    }
    fn jacobian_is_symmetric(&self) -> bool {
        self.0.jacobian_is_symmetric()
    }
    fn depends_on_velocity(&self) -> bool {
        self.0.depends_on_velocity()
    }
}

/// The forces of `system` (leaked, so they live for the process) reporting block by block.
pub fn block_by_block(system: &'static timestep_model::System) -> timestep_model::System {
    let mut out = timestep_model::System::new(system.particles().clone());
    for force in system.force_list() {
        out.add_force(BlockByBlock(force.as_ref()))
            .expect("forces of a valid system");
    }
    out
}

/// CPU seconds of this process so far (all threads), from `/proc/self/stat` (clock ticks of
/// 10 ms); `NaN` where that file is missing.
pub fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields after the command name in parentheses: state is field 3, utime 14, stime 15.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |k: usize| fields.get(k).and_then(|f| f.parse::<f64>().ok());
    match (ticks(11), ticks(12)) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
}

/// Median wall time in ms of `reps` runs of `f` (`reps >= 1`).
pub fn median_ms(reps: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..reps.max(1))
        .map(|_| {
            let s = std::time::Instant::now();
            f();
            1e3 * s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// Linearized backward Euler's matrix `M - dt dF/dv - dt^2 dF/dx` on `scene` (the definite
/// tangent at `dt` after `warmup` of its steps from the initial state): the assembler, whose
/// pattern it lives on, and the values (full, in slot order). The factorization experiments'
/// matrix (`examples/split_factor.rs`, `examples/metis_order.rs`).
pub fn linearized_matrix(scene: &Scene, dt: f64, warmup: usize) -> (TangentAssembler, Vec<f64>) {
    let (_, state) = warmed_stepper(scene, "linearized-backward-euler", dt, warmup);
    let system = &scene.system;
    let asm = TangentAssembler::new(system, TangentMode::Definite).expect("assembler");
    let mut values = vec![0.0; asm.pattern().nnz()];
    let (x, v) = (&state.x, &state.v);
    asm.assemble(system, x, v, state.t, dt, dt * dt, &mut values, None);
    (asm, values)
}
