//! `timestep run`: one scene, one method, to t_end. The flags and their checks (`flags`),
//! the fixed-dt run (`fixed`), the embedded pairs' error-controlled run (`adaptive`), and the
//! result both fill and print (`json`).
mod adaptive;
mod fixed;
mod flags;
mod json;

use crate::output::{Format, FrameWriter, ObjSequence, OutFormat, TrajectoryWriter};
use anyhow::{bail, Context, Result};
use clap::Args;
pub use fixed::execute;
pub use flags::positive;
use flags::{Check, Checked, Every, LinearSolverArg, Tangent};
use std::path::PathBuf;
use timestep_integrators::{
    by_name_configured, embedded_pair, pair_names, Integrator, IntegratorError, LinearSolverChoice,
    MethodSettings, TangentMode,
};
use timestep_precision::RunFailure;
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
    #[arg(long, allow_hyphen_values = true, value_parser = Checked(Check::Seconds("--dt")))]
    pub(crate) dt: Option<f64>,
    /// End time (s); defaults to the scene's t_end.
    #[arg(long = "t-end", allow_hyphen_values = true, value_parser = Checked(Check::Seconds("--t-end")))]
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
    #[arg(long, default_value_t = 1, value_parser = Every)]
    pub(crate) every: usize,
    /// Relative error tolerance of an embedded pair's error-controlled steps (default 1e-3).
    #[arg(long, allow_hyphen_values = true, value_parser = Checked(Check::Rtol))]
    pub(crate) rtol: Option<f64>,
    /// Absolute error tolerance (m, m/s) of an embedded pair's error-controlled steps
    /// (default 1e-6).
    #[arg(long, allow_hyphen_values = true, value_parser = Checked(Check::Atol))]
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
}

impl RunArgs {
    /// The method settings these flags give: the one place a method flag maps into
    /// [`MethodSettings`] (a new method's flags add their fields here).
    pub(crate) fn method_settings(&self) -> MethodSettings {
        MethodSettings {
            tangent: self.tangent.map(TangentMode::from),
            linear_solver: self.linear_solver.map(LinearSolverChoice::from),
            threads: self.threads,
        }
    }
}

/// A flag's value (checked when parsed), else the scene's default, checked here.
fn flag_or_scene(flag: &str, value: Option<f64>, default: Option<f64>) -> Result<Option<f64>> {
    match (value, default) {
        (Some(v), _) => Ok(Some(v)),
        (None, Some(d)) => positive(flag, d).map(Some),
        (None, None) => Ok(None),
    }
}

/// `--t-end`, else the scene's end time.
fn t_end(args: &RunArgs, scene: &Scene) -> Result<f64> {
    Ok(flag_or_scene("--t-end", args.t_end, Some(scene.t_end))?.unwrap_or(scene.t_end))
}

/// Load a scene by name or path, with context naming the flag.
pub fn load_scene(name: &str) -> Result<Scene> {
    timestep_scenes::load(name).with_context(|| format!("--scene {name}"))
}

/// The error of a run that could not start, with the context naming what failed.
fn run_error(e: RunFailure, integrator: &dyn Integrator, scene: &Scene) -> anyhow::Error {
    let method = integrator.info().name;
    match e {
        RunFailure::Setup(e) => {
            anyhow::Error::new(e).context(format!("setting up {method} for {}", scene.name))
        }
        RunFailure::Step(e) => e.into(),
        RunFailure::Adaptive(e) => {
            anyhow::Error::new(e).context(format!("running {method} on {}", scene.name))
        }
    }
}

/// `timestep run`.
pub fn run(args: &RunArgs) -> Result<()> {
    let scene = load_scene(&args.scene)?;
    if let Some(rk) = embedded_pair(&args.method) {
        return adaptive::run_pair(args, &scene, rk);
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
    let dt = flag_or_scene("--dt", args.dt, scene.dt)?.with_context(|| {
        format!(
            "--dt is required: scene '{}' gives no default dt",
            scene.name
        )
    })?;
    let t_end = t_end(args, &scene)?;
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
    result.print(args.json)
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
