//! The result of `timestep run`, filled from a scene run in one place for either schedule,
//! and printed from one place: as JSON, or as the human-readable summary.
use super::method_options::MethodOptions;
use super::step_clock::StepClock;
use crate::joules::{joules, signed_joules};
use crate::output::Written;
use anyhow::Result;
use serde::Serialize;
use timestep_charts::number_format::readable;
use timestep_integrators::{EnergyLedger, Integrator, ScheduledSummary, Tolerances};
use timestep_precision::SceneRun;
use timestep_scenes::Scene;

/// The JSON result of a run. Wall-clock fields end in `seconds`.
#[derive(Serialize)]
pub struct RunJson {
    pub scene: String,
    pub method: String,
    /// The method's options (`tangent`, `linear_solver`, `threads`, `iterations`,
    /// `accelerate`), flattened into this object.
    #[serde(flatten)]
    pub options: MethodOptions,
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
    /// The files `--out` wrote and the earlier frames it removed (absent without `--out`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub out: Option<Written>,
}

/// How `timestep run` ends once its result is printed and written (docs/errors.md, "Exit
/// status"): 0 for a run that did not diverge, 3 for one that did unless `--allow-divergence`.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Exit status 0.
    Completed,
    /// Exit status [`Outcome::DIVERGED_STATUS`], the step and time (s) it diverged at, and
    /// the stable dt to try with the command that measures it ([`stable_dt_hint`]).
    Diverged {
        step: Option<usize>,
        time: Option<f64>,
        hint: String,
    },
}

/// Where a diverged run's stable step lies: the dt `timestep-stability` predicts for
/// `integrator` on `scene` (typed as `scene_arg`), and the command that measures it.
pub fn stable_dt_hint(scene_arg: &str, scene: &Scene, integrator: &dyn Integrator) -> String {
    let method = integrator.info().name;
    let command = format!("`timestep dt-limit --scene {scene_arg} --method {method}` measures it");
    let predicted = timestep_stability::analyse(scene).ok().and_then(|a| {
        timestep_stability::predicted_dt(integrator, a.omega_max, a.zeta)
            .ok()?
            .value()
    });
    match predicted {
        Some(0.0) => format!(
            "{method} is predicted unstable at every dt on {} ({command})",
            scene.name
        ),
        Some(dt) => format!(
            "{method} is predicted stable below dt = {} s on {} ({command})",
            readable(dt),
            scene.name
        ),
        None => format!(
            "no stable-dt prediction for {method} on {}; {command}",
            scene.name
        ),
    }
}

impl Outcome {
    /// The exit status of a diverged run.
    pub const DIVERGED_STATUS: i32 = 3;

    /// The outcome of `result`: diverged only when it did and divergence is not allowed;
    /// `hint` says where the stable dt lies ([`stable_dt_hint`], computed only then).
    pub fn of(result: &RunJson, allow_divergence: bool, hint: impl FnOnce() -> String) -> Self {
        if result.diverged && !allow_divergence {
            Outcome::Diverged {
                step: result.diverged_step,
                time: result.diverged_time,
                hint: hint(),
            }
        } else {
            Outcome::Completed
        }
    }
}

/// What the schedule adds to a run's result: the fixed step, or the error control.
pub enum Stepped {
    /// A fixed-dt run with step `dt` (s).
    Fixed(f64),
    /// An error-controlled run: its tolerances and the stiffness message, if the test fired.
    Adaptive(Tolerances, Option<String>),
}

impl RunJson {
    /// The result of `run` of `integrator` on `scene` to `t_end`, its ledger, its stepping
    /// wall time `seconds` (the ledger's own left out).
    pub fn new(
        scene: &Scene,
        integrator: &dyn Integrator,
        run: SceneRun,
        ledger: &EnergyLedger,
        t_end: f64,
        seconds: f64,
        stepped: Stepped,
    ) -> Self {
        let stats = run.stats;
        let mut json = RunJson {
            scene: scene.name.clone(),
            method: integrator.info().name.to_string(),
            options: MethodOptions::of(integrator),
            dt: 0.0,
            steps: run.summary.steps(),
            t_end,
            diverged: run.summary.diverged(),
            diverged_step: None,
            diverged_time: None,
            non_finite: false,
            failure: run.summary.failure().map(|e| e.to_string()),
            passive: scene.system.is_passive(),
            energy_scale: run.energy_scale,
            energy_initial: 0.0,
            energy_final: 0.0,
            energy_max: 0.0,
            energy_physical_loss: ledger.physical_loss(),
            energy_numerical_change: ledger.numerical_change(),
            newton_iterations: 0,
            rejected_steps: 0,
            force_evals: stats.force_evals,
            factorizations: stats.factorizations,
            linear_iterations: stats.linear_iterations,
            refactorizations: stats.refactorizations,
            f64_fallbacks: stats.f64_fallbacks,
            seconds,
            accepted_steps: run.summary.steps(),
            dt_min: 0.0,
            dt_max: 0.0,
            stiffness_detected: false,
            stiffness: None,
            rtol: None,
            atol: None,
            final_x: Vec::new(),
            final_v: Vec::new(),
            out: None,
        };
        json.schedule_fields(&run.summary, run.state.t, scene.initial.t, stepped);
        json.final_x = run.state.x;
        json.final_v = run.state.v;
        json
    }

    /// The fields whose source depends on the schedule; a fixed-dt run that started at `t0`
    /// diverged at the time of its step ([`StepClock`]).
    fn schedule_fields(
        &mut self,
        summary: &ScheduledSummary,
        t_reached: f64,
        t0: f64,
        stepped: Stepped,
    ) {
        match (summary, stepped) {
            (ScheduledSummary::Fixed(s), Stepped::Fixed(dt)) => {
                self.dt = dt;
                self.diverged_step = s.diverged_step;
                let clock = StepClock::new(t0, dt, self.t_end);
                self.diverged_time = s.diverged_step.map(|k| clock.time(k));
                self.non_finite = s.non_finite;
                (self.energy_initial, self.energy_final) = (s.energy_initial, s.energy_final);
                self.energy_max = s.energy_max;
                self.newton_iterations = s.newton_iterations;
                self.rejected_steps = s.rejected_steps;
                let taken = if s.steps > 0 { dt } else { 0.0 };
                (self.dt_min, self.dt_max) = (taken, taken);
            }
            (ScheduledSummary::Adaptive(s), stepped) => {
                self.dt = s.first_dt;
                // A failure stops the run at the step after the last accepted one.
                let failed = s.failure.as_ref();
                self.diverged_step = s.diverged_step.or(failed.map(|_| s.accepted_steps + 1));
                self.diverged_time = s.diverged_time.or(failed.map(|_| t_reached));
                self.non_finite = s.non_finite;
                (self.energy_initial, self.energy_final) = (s.energy_initial, s.energy_final);
                self.energy_max = s.energy_max;
                self.rejected_steps = s.rejected_steps as u64;
                (self.dt_min, self.dt_max) = (s.dt_min, s.dt_max);
                self.stiffness_detected = s.stiffness_detected;
                if let Stepped::Adaptive(tol, stiffness) = stepped {
                    self.stiffness = stiffness;
                    (self.rtol, self.atol) = (Some(tol.rtol()), Some(tol.atol()));
                }
            }
            (ScheduledSummary::Fixed(_), Stepped::Adaptive(..)) => {
                unreachable!("an error-controlled result from a fixed-dt run")
            }
        }
    }

    /// Print the result: one JSON object with `json`, else the summary.
    pub fn print(&self, json: bool) -> Result<()> {
        if json {
            println!("{}", serde_json::to_string(self)?);
        } else {
            print_summary(self);
        }
        Ok(())
    }
}

/// The human-readable summary of a run.
pub fn print_summary(r: &RunJson) {
    println!(
        "scene {}  method {}  dt {} s  t_end {} s",
        r.scene,
        r.method,
        readable(r.dt),
        readable(r.t_end)
    );
    if let Some(options) = r.options.summary() {
        println!("options: {options}");
    }
    println!("steps {}  wall time {} s", r.steps, readable(r.seconds));
    let scale = r.energy_scale;
    println!(
        "energy: initial {}  final {}  max {}",
        joules(r.energy_initial, scale),
        joules(r.energy_final, scale),
        joules(r.energy_max, scale)
    );
    println!(
        "energy ledger: damping took {}, the integrator changed {}",
        joules(r.energy_physical_loss, scale),
        signed_joules(r.energy_numerical_change, scale)
    );
    if let (Some(rtol), Some(atol)) = (r.rtol, r.atol) {
        println!(
            "error control rtol {} atol {}: accepted {} rejected {}  dt {} ... {} s  force evaluations {}",
            readable(rtol),
            readable(atol),
            r.accepted_steps,
            r.rejected_steps,
            readable(r.dt_min),
            readable(r.dt_max),
            r.force_evals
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
            } else if r.non_finite && k < r.steps {
                // The energy test tripped first; the run went on until the state blew up.
                format!(
                    "energy rose by more than 10x the scene's energy scale; the state became \
                     non-finite after step {} (run stopped)",
                    r.steps
                )
            } else if r.non_finite {
                "the state became non-finite (run stopped)".into()
            } else {
                "energy rose by more than 10x the scene's energy scale".into()
            };
            println!("DIVERGED at step {k} (t = {} s): {why}", readable(t));
        }
        _ => println!("stable: no divergence"),
    }
    if let Some(out) = &r.out {
        println!("{out}");
    }
}
