use crate::{IntegratorError, StepError};
use timestep_model::{State, System};

/// How a method treats the equations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MethodKind {
    /// Explicit: the new state from evaluations at known states.
    Explicit,
    /// Symplectic explicit (partitioned): preserves phase-space area on Hamiltonian systems.
    Symplectic,
    /// Implicit: solves a (non)linear system each step.
    Implicit,
}

impl MethodKind {
    /// Lower-case name ("explicit", "symplectic", "implicit").
    pub fn as_str(self) -> &'static str {
        match self {
            MethodKind::Explicit => "explicit",
            MethodKind::Symplectic => "symplectic",
            MethodKind::Implicit => "implicit",
        }
    }
}

/// What a method is: its CLI name, order, kind and a one-line description.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MethodInfo {
    /// CLI name, e.g. `rk4`.
    pub name: &'static str,
    /// Order of accuracy (global error ~ dt^order).
    pub order: u32,
    /// Explicit, symplectic or implicit.
    pub kind: MethodKind,
    /// One-line description.
    pub description: &'static str,
    /// True when the method also steps any first-order system `y' = f(t, y)`.
    pub first_order_form: bool,
}

/// Counts of the work a stepper has done since it was set up.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EvalStats {
    /// Force (right-hand side) evaluations.
    pub force_evals: u64,
    /// Jacobian evaluations.
    pub jacobian_evals: u64,
    /// Numeric matrix factorizations.
    pub factorizations: u64,
    /// Newton iterations over all steps.
    pub newton_iterations: u64,
    /// Steps whose solve failed and were retried as two half steps.
    pub rejected_steps: u64,
    /// Cholesky factorizations that found the matrix indefinite and fell back to LDL^T or LU.
    pub cholesky_fallbacks: u64,
    /// Linear solves with a factorization (one per Newton iteration, plus rejected reuses).
    pub linear_iterations: u64,
    /// Factorizations that replaced one held for reuse (refreshes of modified or lagged Newton).
    pub refactorizations: u64,
    /// Mixed-precision factorizations redone in `f64`: the `f32` `LL^T` failed or its
    /// refinement stalled (`LinearSolverStats::f64_fallbacks`; counted in `factorizations` too).
    pub f64_fallbacks: u64,
    /// Successful `f32` factorizations of mixed precision (`LinearSolverStats::mixed_factorizations`).
    pub mixed_factorizations: u64,
}

/// What one step did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepReport {
    /// Newton iterations in this step (0 for explicit methods).
    pub newton_iterations: u32,
    /// Solves of this step that failed and were retried as half steps.
    pub rejected_steps: u32,
    /// Potential energy (J) of the state the step started from, when the step computed it
    /// in the same pass as its first forces (bit-identical to `System::potential_energy`);
    /// `simulate` then needs no second pass over the springs for its divergence test.
    pub start_potential_energy: Option<f64>,
    /// Damping power `P = F_damp . v` (W) at the state the step started from, when the step
    /// summed it in the same pass as its first forces
    /// ([`System::forces_potential_and_damping_power_at`](timestep_model::System)); the
    /// energy ledger then needs no pass of its own over the dampers. Equal to the ledger's
    /// own `F_damp . v` to round-off (the summation order differs).
    pub start_damping_power: Option<f64>,
}

/// What [`Stepper::step_into`] did: the step's report, and what the stepper measured in
/// its update loop so that `simulate` needs no pass of its own over the states.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepIntoReport {
    /// The step's own report (as [`Stepper::step`] returns it).
    pub report: StepReport,
    /// Kinetic energy (J) of the state the step started from, bit-identical to
    /// `System::kinetic_energy`, when the update loop summed it while reading the old
    /// velocities; `None`: not measured.
    pub start_kinetic_energy: Option<f64>,
    /// Whether every position and velocity of the new state is finite (the time is not
    /// included), when the update loop checked each value it wrote; `None`: not checked.
    pub end_finite: Option<bool>,
}

/// A method: an algorithm with its options; `init` builds the buffers to step one system.
pub trait Integrator: Send + Sync {
    /// Name, order, kind, description.
    fn info(&self) -> MethodInfo;

    /// Order of accuracy.
    fn order(&self) -> u32 {
        self.info().order
    }

    /// The tangent an implicit method assembles (`None` for explicit methods).
    fn tangent(&self) -> Option<crate::TangentMode> {
        None
    }

    /// How a Newton-based method solves its linear systems, or linearized backward Euler with a
    /// fixed precision or lagged factorizations (`None` for the others and for its default).
    fn linear_solver(&self) -> Option<crate::LinearSolverChoice> {
        None
    }

    /// Threads of the implicit methods' Cholesky factorizations (`None` for methods without
    /// a linear solve).
    fn threads(&self) -> Option<usize> {
        None
    }

    /// Iterations per step of a method that iterates a fixed number of times (XPBD's
    /// Gauss-Seidel passes, projective dynamics' local/global iterations); `None` for others.
    fn iterations(&self) -> Option<usize> {
        None
    }

    /// How projective dynamics accelerates its iterations (`None` for every other method).
    fn acceleration(&self) -> Option<crate::Acceleration> {
        None
    }

    /// The slack of XPBD's tethers when they are on (`None` for every other method and
    /// without tethers).
    fn tethers(&self) -> Option<f64> {
        None
    }

    /// The order XPBD's passes visit the constraints in (`None` for every other method).
    fn constraint_order(&self) -> Option<crate::ConstraintOrder> {
        None
    }

    /// The method as an embedded pair, when it has an error estimate for error-controlled
    /// steps ([`simulate_adaptive`](crate::simulate_adaptive)); `None` for the others.
    fn embedded_pair(&self) -> Option<&crate::ExplicitRk> {
        None
    }

    /// Allocate everything needed to step `system`; `step` then allocates nothing.
    fn init(&self, system: &System) -> Result<Box<dyn Stepper>, IntegratorError>;
}

/// A method set up for one system: its buffers (and history, for multistep methods).
pub trait Stepper: Send {
    /// Advance `state` by `dt` seconds. On error the state is unchanged.
    fn step(
        &mut self,
        system: &System,
        state: &mut State,
        dt: f64,
    ) -> Result<StepReport, StepError>;

    /// Advance `from` by `dt` seconds into `to`, whose buffers are overwritten (no
    /// allocation when their lengths match `from`'s): `to` ends bit for bit where
    /// [`step`](Self::step) would leave a copy of `from`, and `from` is untouched, so a
    /// caller that keeps `from` has its rollback copy without copying. The default copies
    /// `from` into `to` and calls `step`, measuring nothing else; a stepper that overrides it
    /// also reports `from`'s kinetic energy and `to`'s finiteness from its update loop
    /// ([`StepIntoReport`]). On error `to` is unspecified.
    fn step_into(
        &mut self,
        system: &System,
        from: &State,
        to: &mut State,
        dt: f64,
    ) -> Result<StepIntoReport, StepError> {
        to.clone_from(from);
        let report = self.step(system, to, dt)?;
        Ok(StepIntoReport {
            report,
            ..StepIntoReport::default()
        })
    }

    /// Work counted since set-up.
    fn stats(&self) -> EvalStats;

    /// Forget history (cached evaluations, previous steps) after the state was changed from outside.
    fn reset(&mut self) {}

    /// Steps of history a multistep method uses (0 for one-step methods, 1 for BDF2).
    fn history_len(&self) -> usize {
        0
    }

    /// Give a multistep method the state one step back, taken with step `dt`, so that the
    /// next step from a state at `previous.t + dt` uses it (stability probes use this).
    /// Returns false (and does nothing) for one-step methods.
    fn set_previous(&mut self, _previous: &State, _dt: f64) -> bool {
        false
    }
}

/// Check the arguments common to every step.
pub(crate) fn check_step(system: &System, state: &State, dt: f64) -> Result<(), StepError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(StepError::InvalidDt { dt, at_time: None });
    }
    let dof = system.dof();
    for (what, len) in [("positions", state.x.len()), ("velocities", state.v.len())] {
        if len != dof {
            return Err(StepError::DimensionMismatch {
                what,
                expected: dof,
                found: len,
            });
        }
    }
    Ok(())
}

/// [`check_step`] of `from` for a `step_into`, then `to` sized like `from` (a copy of it when
/// its lengths differ: no allocation once they match).
pub(crate) fn check_step_into(
    system: &System,
    from: &State,
    to: &mut State,
    dt: f64,
) -> Result<(), StepError> {
    check_step(system, from, dt)?;
    if to.x.len() != from.x.len() || to.v.len() != from.v.len() {
        to.clone_from(from);
    }
    Ok(())
}
