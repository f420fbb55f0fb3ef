//! `timestep run`: one scene, one method, to t_end.
use crate::output::{Format, FrameWriter, ObjSequence, OutFormat, TrajectoryWriter};
use anyhow::{bail, Context, Result};
use clap::Args;
use serde::Serialize;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;
use timestep_integrators::{
    by_name_configured, embedded_pair, pair_names, simulate_observed, Acceleration, EnergyLedger,
    Integrator, IntegratorError, LinearSolverChoice, MethodSettings, RunOptions, RunSummary,
    TangentMode,
};
use timestep_scenes::Scene;

/// Arguments of `timestep run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// A built-in scene (oscillator, damped-oscillator, pendulum, chain-N, cloth-N) or a TOML file.
    #[arg(long)]
    pub(crate) scene: String,
    /// Method name (see `timestep methods`).
    #[arg(long)]
    pub(crate) method: String,
    /// Time step (s); defaults to the scene file's `dt` if it has one.
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) dt: Option<f64>,
    /// End time (s); defaults to the scene's t_end.
    #[arg(long = "t-end", allow_hyphen_values = true)]
    pub(crate) t_end: Option<f64>,
    /// Write the trajectory to this file (.csv, or .jsonl/.json for JSON lines), or an OBJ
    /// sequence: a `.obj` pattern such as `frames/frame_####.obj`, or a directory with `--format obj`.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Format of --out when its extension does not say (csv, jsonl, obj).
    #[arg(long, value_enum)]
    pub(crate) format: Option<OutFormat>,
    /// Write every K-th step to --out (the first and last are always written). With an
    /// embedded pair (bs3, dopri5, tsit5) and a dt, frames at the exact times j K dt by dense
    /// output instead.
    #[arg(long, default_value_t = 1)]
    pub(crate) every: usize,
    /// Relative error tolerance of an embedded pair's error-controlled steps (default 1e-3).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) rtol: Option<f64>,
    /// Absolute error tolerance (m, m/s) of an embedded pair's error-controlled steps
    /// (default 1e-6).
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) atol: Option<f64>,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    pub(crate) json: bool,
    /// Tangent of an implicit method's linear systems: exact, symmetric or definite
    /// (default: the method's own; see docs/methods.md).
    #[arg(long, value_enum)]
    pub(crate) tangent: Option<Tangent>,
    #[command(flatten)]
    pub(crate) work: crate::work::MaxSteps,
    /// Linear solves of backward-euler, implicit-midpoint and bdf2: direct (modified Newton,
    /// one f64 factorization per step), mixed (the same with an f32 factor refined in f64),
    /// lagged (factorizations kept across steps) or full-newton (a factorization every
    /// iteration); default direct. For linearized-backward-euler: direct (f64), mixed (f32
    /// refined in f64) or lagged (CG preconditioned by an earlier step's factor); default
    /// auto (mixed from 1e8 factorization flops on). See docs/newton.md.
    #[arg(long = "linear-solver", value_enum)]
    pub(crate) linear_solver: Option<LinearSolverArg>,
    /// Threads of the implicit methods' Cholesky factorizations (faer's parallel kernels on
    /// the large supernodes; default 1). The results are the same bits for any count; see
    /// docs/newton.md, "Threads".
    #[arg(long)]
    pub(crate) threads: Option<usize>,
    /// Iterations per step of xpbd (Gauss-Seidel passes, default 1) and
    /// projective-dynamics (local/global or L-BFGS iterations, default 10); at least 1.
    #[arg(long)]
    pub(crate) iterations: Option<usize>,
    /// Acceleration of projective-dynamics' iterations: none, chebyshev or lbfgs (default);
    /// see docs/methods.md, "Projective dynamics".
    #[arg(long, value_enum)]
    pub(crate) accelerate: Option<AccelerateArg>,
}

/// The `--accelerate` choices.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum AccelerateArg {
    /// Plain local/global iterations.
    None,
    /// Chebyshev semi-iteration (Wang 2015).
    Chebyshev,
    /// L-BFGS with the global matrix as initial Hessian (Liu, Bouaziz, Kavan 2017).
    Lbfgs,
}

impl From<AccelerateArg> for Acceleration {
    fn from(a: AccelerateArg) -> Self {
        match a {
            AccelerateArg::None => Acceleration::None,
            AccelerateArg::Chebyshev => Acceleration::Chebyshev,
            AccelerateArg::Lbfgs => Acceleration::Lbfgs,
        }
    }
}

impl RunArgs {
    /// The implicit-method settings these flags give.
    pub(crate) fn method_settings(&self) -> MethodSettings {
        MethodSettings {
            tangent: self.tangent.map(TangentMode::from),
            linear_solver: self.linear_solver.map(LinearSolverChoice::from),
            threads: self.threads,
            iterations: self.iterations,
            accelerate: self.accelerate.map(Acceleration::from),
        }
    }
}

/// The `--linear-solver` choices.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum LinearSolverArg {
    /// Full Newton: a fresh factorization at every Newton iteration (for comparison).
    FullNewton,
    /// Modified Newton: one f64 factorization per step, refreshed when convergence is poor.
    Direct,
    /// Modified Newton with an f32 factorization refined in f64 to the same residual.
    Mixed,
    /// Modified Newton with the factorization also kept across steps.
    Lagged,
}

impl From<LinearSolverArg> for LinearSolverChoice {
    fn from(l: LinearSolverArg) -> Self {
        match l {
            LinearSolverArg::FullNewton => LinearSolverChoice::FullNewton,
            LinearSolverArg::Direct => LinearSolverChoice::Direct,
            LinearSolverArg::Mixed => LinearSolverChoice::Mixed,
            LinearSolverArg::Lagged => LinearSolverChoice::Lagged,
        }
    }
}

/// The `--tangent` choices.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum Tangent {
    /// The exact dF/dx, dF/dv (LU with spring damping).
    Exact,
    /// Its symmetric part (Cholesky).
    Symmetric,
    /// Negative-semidefinite approximation (always Cholesky).
    Definite,
}

impl From<Tangent> for TangentMode {
    fn from(t: Tangent) -> Self {
        match t {
            Tangent::Exact => TangentMode::Exact,
            Tangent::Symmetric => TangentMode::Symmetric,
            Tangent::Definite => TangentMode::Definite,
        }
    }
}

/// The JSON result of a run. Wall-clock fields end in `seconds`.
#[derive(Serialize)]
pub struct RunJson {
    pub scene: String,
    pub method: String,
    /// The tangent of an implicit method (`exact`, `symmetric`, `definite`), else null.
    pub tangent: Option<&'static str>,
    /// The linear solver of a Newton method (`full-newton`, `direct`, `mixed`, `lagged`), else null.
    pub linear_solver: Option<&'static str>,
    /// Threads of an implicit method's factorizations, else null.
    pub threads: Option<usize>,
    /// Iterations per step of xpbd and projective-dynamics (absent for other methods).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub iterations: Option<usize>,
    /// Projective dynamics' acceleration (`none`, `chebyshev`, `lbfgs`; absent otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accelerate: Option<&'static str>,
    pub dt: f64,
    pub steps: usize,
    pub t_end: f64,
    pub diverged: bool,
    pub diverged_step: Option<usize>,
    pub diverged_time: Option<f64>,
    pub non_finite: bool,
    pub failure: Option<String>,
    pub passive: bool,
    pub energy_scale: Option<f64>,
    pub energy_initial: f64,
    pub energy_final: f64,
    pub energy_max: f64,
    /// Energy the damping forces took out over the run (J), by the energy ledger.
    pub energy_physical_loss: f64,
    /// Energy change the damping forces do not explain: the integrator's own (J).
    pub energy_numerical_change: f64,
    pub newton_iterations: u64,
    pub rejected_steps: u64,
    pub force_evals: u64,
    pub factorizations: u64,
    /// Linear solves with a factorization (Newton iterations plus rejected reuses).
    pub linear_iterations: u64,
    /// Factorizations that refreshed one held for reuse.
    pub refactorizations: u64,
    /// Mixed-precision factorizations redone in `f64` (the `f32` one failed or stalled).
    pub f64_fallbacks: u64,
    pub seconds: f64,
    /// Accepted steps (= steps).
    pub accepted_steps: usize,
    /// Smallest and largest step taken (s), leaving out a last step shortened to land on t_end.
    pub dt_min: f64,
    pub dt_max: f64,
    /// True when an embedded pair's stiffness test fired (always false at a fixed dt).
    pub stiffness_detected: bool,
    /// The stiffness message with its suggestion, when the test fired.
    pub stiffness: Option<String>,
    /// Tolerances of an error-controlled run, else null.
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
    pub final_x: Vec<f64>,
    pub final_v: Vec<f64>,
}

/// Check a positive finite number given on the command line.
pub fn positive(flag: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        bail!("{flag} must be a positive finite number of seconds, got {value}")
    }
}

/// Load a scene by name or path, with context naming the flag.
pub fn load_scene(name: &str) -> Result<Scene> {
    timestep_scenes::load(name).with_context(|| format!("--scene {name}"))
}

/// Run `scene` with `method` and return the JSON result (and write `out` if given).
pub fn execute(
    scene: &Scene,
    integrator: &dyn Integrator,
    dt: f64,
    t_end: f64,
    mut writer: Option<(&mut FrameWriter, usize)>,
    progress: bool,
    max_steps: usize,
) -> Result<RunJson> {
    let method = integrator.info().name;
    let system = &scene.system;
    let planned = crate::work::run_steps(scene.initial.t, t_end, dt, max_steps)?;
    system
        .validate_state(&scene.initial)
        .context("initial state")?;
    let mut stepper = integrator
        .init(system)
        .with_context(|| format!("setting up {method} for {}", scene.name))?;
    let mut state = scene.initial.clone();
    let passive = system.is_passive();
    let energy_scale = passive.then(|| scene.energy_scale());
    let options = RunOptions {
        max_steps,
        ..RunOptions::new(dt, t_end, energy_scale)
    };
    let bar = (progress && planned >= 10_000 && std::io::stderr().is_terminal())
        .then(|| indicatif::ProgressBar::new(planned as u64));
    let mut ledger = EnergyLedger::for_order(system, integrator.order());
    // The ledger's own evaluations are timed apart and left out of `seconds`. It takes each
    // state's energy (and, from symplectic Euler, the damping power) from the run's
    // `ObservedEnergy`, so for the trapezoid rule it makes no pass of its own over the forces.
    let mut ledger_seconds = 0.0;
    let start = Instant::now();
    let summary: RunSummary = simulate_observed(
        system,
        stepper.as_mut(),
        &mut state,
        &options,
        &mut |k, s, seen| {
            let ledger_start = Instant::now();
            ledger.observe_with(system, s, seen.energy, seen.damping_power);
            ledger_seconds += ledger_start.elapsed().as_secs_f64();
            if let Some((w, every)) = writer.as_mut() {
                if k % *every == 0 || k == planned {
                    w.write(k, s, seen.energy);
                }
            }
            if let Some(b) = &bar {
                if k % 1000 == 0 {
                    b.set_position(k as u64);
                }
            }
        },
    )?;
    let seconds = start.elapsed().as_secs_f64() - ledger_seconds;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if let Some((w, every)) = writer {
        // The last finite state, if the run stopped early and it was not written yet.
        if summary.steps < planned && summary.steps % every != 0 {
            w.write(summary.steps, &state, summary.energy_final);
        }
    }
    let stats = stepper.stats();
    Ok(RunJson {
        scene: scene.name.clone(),
        method: method.to_string(),
        tangent: integrator.tangent().map(|t| match t {
            TangentMode::Exact => "exact",
            TangentMode::Symmetric => "symmetric",
            TangentMode::Definite => "definite",
        }),
        linear_solver: integrator.linear_solver().map(|l| match l {
            LinearSolverChoice::FullNewton => "full-newton",
            LinearSolverChoice::Direct => "direct",
            LinearSolverChoice::Mixed => "mixed",
            LinearSolverChoice::Lagged => "lagged",
        }),
        threads: integrator.threads(),
        iterations: integrator.iterations(),
        accelerate: integrator.acceleration().map(Acceleration::as_str),
        dt,
        steps: summary.steps,
        t_end,
        diverged: summary.diverged(),
        diverged_step: summary.diverged_step,
        diverged_time: summary.diverged_time,
        non_finite: summary.non_finite,
        failure: summary.failure.as_ref().map(|e| e.to_string()),
        passive,
        energy_scale,
        energy_initial: summary.energy_initial,
        energy_final: summary.energy_final,
        energy_max: summary.energy_max,
        energy_physical_loss: ledger.physical_loss(),
        energy_numerical_change: ledger.numerical_change(),
        newton_iterations: summary.newton_iterations,
        rejected_steps: summary.rejected_steps,
        force_evals: stats.force_evals,
        factorizations: stats.factorizations,
        linear_iterations: stats.linear_iterations,
        refactorizations: stats.refactorizations,
        f64_fallbacks: stats.f64_fallbacks,
        seconds,
        accepted_steps: summary.steps,
        dt_min: if summary.steps > 0 { dt } else { 0.0 },
        dt_max: if summary.steps > 0 { dt } else { 0.0 },
        stiffness_detected: false,
        stiffness: None,
        rtol: None,
        atol: None,
        final_x: state.x,
        final_v: state.v,
    })
}

/// `timestep run`.
pub fn run(args: &RunArgs) -> Result<()> {
    if args.every == 0 {
        bail!("--every must be a whole number >= 1, got 0");
    }
    let scene = load_scene(&args.scene)?;
    if let Some(rk) = embedded_pair(&args.method) {
        return crate::adaptive_run::run_pair(args, &scene, rk);
    }
    if args.rtol.is_some() || args.atol.is_some() {
        let flag = if args.rtol.is_some() {
            "--rtol"
        } else {
            "--atol"
        };
        let e = IntegratorError::NotAdaptive {
            name: args.method.clone(),
            pairs: pair_names().join(", "),
        };
        bail!("{flag}: {e}");
    }
    let dt = match args.dt.or(scene.dt) {
        Some(dt) => positive("--dt", dt)?,
        None => bail!(
            "--dt is required: scene '{}' gives no default dt",
            scene.name
        ),
    };
    let t_end = positive("--t-end", args.t_end.unwrap_or(scene.t_end))?;
    crate::work::run_steps(scene.initial.t, t_end, dt, args.work.max_steps)?;
    let integrator =
        by_name_configured(&args.method, &args.method_settings()).context("--method")?;
    let mut writer = match &args.out {
        Some(path) => Some(frame_writer(path, args.format, &scene)?),
        None => None,
    };
    let result = execute(
        &scene,
        integrator.as_ref(),
        dt,
        t_end,
        writer.as_mut().map(|w| (w, args.every)),
        !args.json,
        args.work.max_steps,
    )?;
    if let Some(w) = writer {
        w.finish()?;
    }
    if args.json {
        println!("{}", serde_json::to_string(&result)?);
    } else {
        print_summary(&result);
    }
    Ok(())
}

/// The writer `--out` and `--format` ask for (fails before any work on a bad path).
pub fn frame_writer(
    path: &std::path::Path,
    format: Option<OutFormat>,
    scene: &Scene,
) -> Result<FrameWriter> {
    let particles = scene.system.particle_count();
    Ok(match OutFormat::resolve(path, format) {
        Some(OutFormat::Obj) => {
            let springs = scene.springs.iter().map(|s| (s.i, s.j)).collect();
            FrameWriter::Obj(ObjSequence::create(path, &scene.name, springs)?)
        }
        Some(OutFormat::Csv) => {
            FrameWriter::Trajectory(TrajectoryWriter::create_as(path, particles, Format::Csv)?)
        }
        Some(OutFormat::Jsonl) => FrameWriter::Trajectory(TrajectoryWriter::create_as(
            path,
            particles,
            Format::JsonLines,
        )?),
        None => FrameWriter::Trajectory(TrajectoryWriter::create(path, particles)?),
    })
}

/// The human-readable summary of a run.
pub fn print_summary(r: &RunJson) {
    println!(
        "scene {}  method {}  dt {} s  t_end {} s",
        r.scene, r.method, r.dt, r.t_end
    );
    println!("steps {}  wall time {:.3} s", r.steps, r.seconds);
    println!(
        "energy: initial {:.6e} J  final {:.6e} J  max {:.6e} J",
        r.energy_initial, r.energy_final, r.energy_max
    );
    println!(
        "energy ledger: damping took {:.6e} J, the integrator changed {:+.6e} J",
        r.energy_physical_loss, r.energy_numerical_change
    );
    if let (Some(rtol), Some(atol)) = (r.rtol, r.atol) {
        println!(
            "error control rtol {rtol:e} atol {atol:e}: accepted {} rejected {}  dt {:.4e} ... {:.4e} s  force evaluations {}",
            r.accepted_steps, r.rejected_steps, r.dt_min, r.dt_max, r.force_evals
        );
        if let Some(msg) = &r.stiffness {
            println!("{msg}");
        }
    } else if r.newton_iterations > 0 || r.rejected_steps > 0 {
        println!(
            "newton iterations {}  rejected steps {}",
            r.newton_iterations, r.rejected_steps
        );
    }
    match (r.diverged_step, r.diverged_time) {
        (Some(k), Some(t)) => {
            let why = if let (Some(f), Some(_)) = (&r.failure, r.rtol) {
                format!("the error-controlled run stopped: {f}")
            } else if let Some(f) = &r.failure {
                format!("an implicit step failed: {f}")
            } else if r.non_finite {
                "the state became non-finite (run stopped)".into()
            } else {
                "energy rose by more than 10x the scene's energy scale".into()
            };
            println!("DIVERGED at step {k} (t = {t} s): {why}");
        }
        _ => println!("stable: no divergence"),
    }
}
