//! The flags of `timestep run`, and the one place where the method flags map into the
//! methods' settings.
use super::flags::{AccelerateArg, Check, Checked, LinearSolverArg, OrderArg, Tangent};
use crate::output::OutFormat;
use crate::whole_number::WholeNumber;
use clap::Args;
use std::path::PathBuf;
use timestep_integrators::{
    Acceleration, ConstraintOrder, LinearSolverChoice, MethodSettings, TangentMode,
};

/// Arguments of `timestep run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// A built-in scene (oscillator, damped-oscillator, pendulum, chain-N, cloth-N) or a TOML file.
    #[arg(long)]
    pub(crate) scene: String,
    /// Method name (see `timestep methods`; any case, `_` for `-`).
    #[arg(long, value_parser = crate::method_name::MethodName(false))]
    pub(crate) method: String,
    /// Time step (s, or a fraction such as 1/60); defaults to the scene file's `dt` if it has one.
    #[arg(long, allow_hyphen_values = true, value_parser = Checked(Check::Seconds("--dt")))]
    pub(crate) dt: Option<f64>,
    /// End time (s, or a fraction); defaults to the scene's t_end.
    #[arg(long = "t-end", allow_hyphen_values = true, value_parser = Checked(Check::Seconds("--t-end")))]
    pub(crate) t_end: Option<f64>,
    /// Write the trajectory to this file (.csv; .jsonl for JSON lines; .json for one JSON
    /// array), a PC2 point cache for Blender's Mesh Cache modifier (.pc2, with the OBJ of the
    /// first frame beside it, same stem), or an OBJ sequence: a `.obj` pattern such as
    /// `frames/frame_####.obj`, or a directory with `--format obj`. An OBJ sequence first
    /// removes the frames of the same pattern an earlier run left there (other files stay), so
    /// old and new frames never mix. What was written, and removed, is printed.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Format of --out when its extension does not say (csv, jsonl, json, obj, pc2).
    #[arg(long, value_enum)]
    pub(crate) format: Option<OutFormat>,
    /// Frames per second F (or a fraction such as 30000/1001): the step is dt = 1/(F N) with
    /// N = --substeps, and --out gets one state per frame (every N-th step). Instead of --dt
    /// and --every.
    #[arg(long, allow_hyphen_values = true, conflicts_with_all = ["dt", "every"],
        value_parser = Checked(Check::Rate("--fps")))]
    pub(crate) fps: Option<f64>,
    /// Steps per frame N with --fps (default 1).
    #[arg(long, allow_hyphen_values = true, value_parser = WholeNumber("--substeps"))]
    pub(crate) substeps: Option<usize>,
    /// OBJ output (obj, pc2): write the springs as `l` elements beside the scene's faces
    /// (without faces, as for a chain, the springs are always written as lines).
    #[arg(long = "spring-lines")]
    pub(crate) spring_lines: bool,
    /// Write every K-th step to --out (the first and last are always written). With an
    /// embedded pair (bs3, dopri5, tsit5) and a dt, frames at the exact times j K dt by dense
    /// output instead.
    #[arg(long, default_value_t = 1, allow_hyphen_values = true, value_parser = WholeNumber("--every"))]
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
    /// Exit 0 after a run that diverged (for stability studies); without it a diverged run
    /// exits with status 3 after printing its summary or JSON and writing --out.
    #[arg(long = "allow-divergence")]
    pub(crate) allow_divergence: bool,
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
    /// Threads of the run: a rayon pool of N threads, across which the damped spring force
    /// splits (from 8,192 springs on; default: rayon's global pool), the implicit methods'
    /// Cholesky factorizations run (faer's parallel kernels on the large supernodes; default
    /// 1), and xpbd's passes split (large colours and tether slots; default 2, see
    /// docs/methods.md, "XPBD"). Not for projective-dynamics. The results are the same bits for
    /// any count; see docs/newton.md, "Threads", and docs/benchmarks.md, "Kernels: spring
    /// forces".
    #[arg(long, allow_hyphen_values = true, value_parser = WholeNumber("--threads"))]
    pub(crate) threads: Option<usize>,
    /// Iterations per step of xpbd (Gauss-Seidel passes, default 1) and
    /// projective-dynamics (local/global or L-BFGS iterations, default 10); at least 1, e.g.
    /// 100 or 1e3. They multiply the run's steps in its work bound (`--max-steps`).
    #[arg(long, allow_hyphen_values = true, value_parser = WholeNumber("--iterations"))]
    pub(crate) iterations: Option<usize>,
    /// Acceleration of projective-dynamics' iterations: none, chebyshev or lbfgs (default);
    /// see docs/methods.md, "Projective dynamics".
    #[arg(long, value_enum)]
    pub(crate) accelerate: Option<AccelerateArg>,
    /// xpbd only: tethers (long-range attachments) of this slack, a finite number >= 1: each
    /// free particle kept within SLACK times its initial distance to its nearest (up to 4)
    /// pinned particles; needs a pinned particle. See docs/methods.md, "XPBD", "Tethers".
    #[arg(long, value_name = "SLACK", allow_hyphen_values = true,
        value_parser = Checked(Check::TetherSlack))]
    pub(crate) tethers: Option<f64>,
    /// xpbd only: the order of the constraints in a pass: scene or coloured (default coloured);
    /// see docs/methods.md, "XPBD", "Coloured order".
    #[arg(long, value_enum)]
    pub(crate) order: Option<OrderArg>,
}

impl RunArgs {
    /// The step the flags give (s): `--dt`, or 1/(F N) from `--fps F --substeps N`; checked.
    pub(crate) fn dt(&self) -> anyhow::Result<Option<f64>> {
        let Some(fps) = self.fps else {
            if let Some(n) = self.substeps {
                anyhow::bail!("--substeps {n} needs --fps: the substeps of which frame rate?");
            }
            return Ok(self.dt);
        };
        let n = self.substeps.unwrap_or(1);
        let dt = 1.0 / (fps * n as f64);
        if dt.is_finite() && dt > 0.0 {
            Ok(Some(dt))
        } else {
            anyhow::bail!("--fps {fps} --substeps {n}: dt = 1/(F N) = {dt} s is not a positive finite number of seconds")
        }
    }

    /// Steps per state written to --out: N with `--fps`, else `--every`.
    pub(crate) fn every(&self) -> usize {
        match self.fps {
            Some(_) => self.substeps.unwrap_or(1),
            None => self.every,
        }
    }

    /// Time between written states (s) of a pair's dense output: 1/F with `--fps`, else
    /// dt K with `--every K`.
    pub(crate) fn frame_interval(&self, dt: f64) -> f64 {
        match self.fps {
            Some(fps) => 1.0 / fps,
            None => dt * self.every as f64,
        }
    }

    /// The method settings these flags give: the one place a method flag maps into
    /// [`MethodSettings`] (a new method's flags add their fields here).
    pub(crate) fn method_settings(&self) -> MethodSettings {
        MethodSettings {
            tangent: self.tangent.map(TangentMode::from),
            linear_solver: self.linear_solver.map(LinearSolverChoice::from),
            threads: self.threads,
            iterations: self.iterations,
            accelerate: self.accelerate.map(Acceleration::from),
            tethers: self.tethers,
            order: self.order.map(ConstraintOrder::from),
        }
    }
}
