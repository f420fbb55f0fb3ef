//! The tolerance check: a short work-precision run of a finalist against a converged reference.
use crate::candidate::{Accuracy, EnergySplit, RunWork};
use crate::AdviceError;
use std::path::Path;
use timestep_integrators::{EnergyLedger, Integrator, Observation, Schedule, DEFAULT_MAX_STEPS};
use timestep_model::State;
use timestep_precision::{position_error, run_scene, PrecisionError, Reference, ReferenceOptions};
use timestep_scenes::Scene;

/// Run `method` at `dt` from the scene's initial state to `t_end` with the energy ledger of
/// `timestep run` (the rule for its order, fed the run's own energies): the final state,
/// whether the run diverged (the rule of `timestep run`), and where the energy went.
pub fn energy_split(
    scene: &Scene,
    method: &dyn Integrator,
    dt: f64,
    t_end: f64,
) -> Result<(State, bool, EnergySplit), PrecisionError> {
    let (state, diverged, split, _) = ledger_run(scene, method, dt, t_end)?;
    Ok((state, diverged, split))
}

/// [`energy_split`], and the run's counted work and wall time.
pub(crate) fn ledger_run(
    scene: &Scene,
    method: &dyn Integrator,
    dt: f64,
    t_end: f64,
) -> Result<(State, bool, EnergySplit, RunWork), PrecisionError> {
    let system = &scene.system;
    let mut ledger = EnergyLedger::for_order(system, method.order());
    let run = run_scene(
        scene,
        method,
        Schedule::Fixed { dt },
        t_end,
        DEFAULT_MAX_STEPS,
        &mut |o, s, seen| {
            if let (Observation::Step(_), Some(seen)) = (o, seen) {
                ledger.observe_with(system, s, seen.energy, seen.damping_power);
            }
        },
    )
    .map_err(|source| PrecisionError::Run {
        method: method.info().name.to_string(),
        dt,
        source,
    })?;
    let diverged = run.summary.diverged() || !run.state.is_finite();
    let split = EnergySplit {
        t_end,
        numerical_j: ledger.numerical_change(),
        damping_j: ledger.physical_loss(),
    };
    let steps = run.summary.steps().max(1) as f64;
    let work = RunWork {
        t_end,
        seconds: run.seconds,
        newton_per_step: run.stats.newton_iterations as f64 / steps,
    };
    Ok((run.state, diverged, split, work))
}

/// The reference's check target is this fraction of the tolerance, so that its own error
/// (about its check difference) takes at most a tenth of the tolerance.
pub const REFERENCE_SHARE: f64 = 0.1;

/// The wall-time budget (s) of the advice's reference check runs: 1e9 s, so the halvings
/// (`max_halvings`), not the load, end them.
pub const REFERENCE_BUDGET: f64 = 1e9;

/// Length (s) of the accuracy run: `t_end` (the scene's when `None`) rounded to a whole number
/// of frames, at least one, so every candidate ends exactly where the reference does.
pub fn accuracy_t_end(scene: &Scene, frame: f64, t_end: Option<f64>) -> f64 {
    let t = t_end.unwrap_or(scene.t_end);
    (t / frame).round().max(1.0) * frame
}

/// The default tolerance is this fraction of the scene's initial bounding-box diagonal (1%).
pub const DEFAULT_TOLERANCE_SHARE: f64 = 0.01;

/// The tolerance (m) advice applies when none is given: [`DEFAULT_TOLERANCE_SHARE`] of the
/// diagonal of the box around every particle's initial position (pinned ones included),
/// 1 cm for a scene whose particles all start at one point.
pub fn default_tolerance(scene: &Scene) -> f64 {
    let x = &scene.initial.x;
    let mut diagonal2 = 0.0;
    for axis in 0..3 {
        let along = x.iter().skip(axis).step_by(3);
        let (lo, hi) = along.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
        if hi >= lo {
            diagonal2 += (hi - lo) * (hi - lo);
        }
    }
    let diagonal = f64::sqrt(diagonal2);
    if diagonal.is_finite() && diagonal > 0.0 {
        DEFAULT_TOLERANCE_SHARE * diagonal
    } else {
        DEFAULT_TOLERANCE_SHARE
    }
}

/// A converged reference and the tolerance candidates are held to.
#[derive(Debug, Clone)]
pub struct AccuracyCheck {
    /// The rk4 reference of `timestep-precision` over `[0, t_end]`.
    pub reference: Reference,
    /// End time (s) of every accuracy run.
    pub t_end: f64,
    /// Largest position error (m) allowed.
    pub tolerance: f64,
}

impl AccuracyCheck {
    /// Make the reference for `scene` over `[0, t_end]` (or read it from `cache_dir`), its
    /// check target `REFERENCE_SHARE * tolerance` (the other reference options are the
    /// defaults).
    pub fn new(
        scene: &Scene,
        t_end: f64,
        tolerance: f64,
        cache_dir: Option<&Path>,
    ) -> Result<Self, PrecisionError> {
        let options = Self::reference_options(tolerance);
        let reference = Reference::obtain(scene, t_end, cache_dir, &options)?;
        Ok(Self {
            reference,
            t_end,
            tolerance,
        })
    }

    /// The options of the reference for `tolerance`: the defaults, with the check target
    /// `REFERENCE_SHARE * tolerance` and a wall-time budget of `REFERENCE_BUDGET`, in
    /// effect none (a budget would make the reference, and so every error, depend on the
    /// machine's load; the halvings bound it).
    pub fn reference_options(tolerance: f64) -> ReferenceOptions {
        ReferenceOptions {
            tolerance: REFERENCE_SHARE * tolerance,
            budget: REFERENCE_BUDGET,
            ..ReferenceOptions::default()
        }
    }

    /// `ToleranceBelowResolution` when the reference's check difference exceeds
    /// `REFERENCE_SHARE * tolerance` (its halvings ran out before its target).
    pub fn resolves(&self) -> Result<(), AdviceError> {
        let check = self.reference.check_difference;
        if check <= REFERENCE_SHARE * self.tolerance {
            return Ok(());
        }
        Err(AdviceError::ToleranceBelowResolution {
            tolerance: self.tolerance,
            resolution: check / REFERENCE_SHARE,
            reference: self.reference.description.clone(),
        })
    }

    /// Run `method` at `dt` to `t_end` (with the energy ledger, [`energy_split`]) and compare
    /// with the reference. Within the tolerance
    /// when `error + check difference <= tolerance`: the reference's own error is about its
    /// check difference, so the true error is then below the tolerance too.
    pub fn check(
        &self,
        scene: &Scene,
        method: &dyn Integrator,
        dt: f64,
    ) -> Result<(Accuracy, EnergySplit, RunWork), PrecisionError> {
        let (state, diverged, split, work) = ledger_run(scene, method, dt, self.t_end)?;
        let error = position_error(&self.reference, &state.x);
        let energy_change = scene.system.total_energy(&state) - self.reference.energy;
        let accuracy = Accuracy {
            error,
            energy_change,
            diverged,
            within: !diverged && error + self.reference.check_difference <= self.tolerance,
        };
        Ok((accuracy, split, work))
    }
}
