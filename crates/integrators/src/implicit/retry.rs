//! Half-step retries shared by the implicit methods: a step whose solve fails is retried as
//! two half steps, recursively, down to a bounded depth.
use crate::method::check_step;
use crate::{StepError, StepReport};
use timestep_model::{State, System};
use timestep_newton::NewtonError;

/// One attempt at an implicit step of size `h`; the state changes only on success.
pub(crate) trait ImplicitAttempt {
    /// Try the step; on success return the Newton iterations it took.
    fn attempt(&mut self, system: &System, state: &mut State, h: f64) -> Result<u32, NewtonError>;
}

/// Where a stepper keeps what the retries need.
#[derive(Default)]
pub(crate) struct Retries {
    /// How many times a step may be halved.
    pub max_halvings: u32,
    /// The state at the start of the step, restored when it fails for good.
    pub backup: State,
    /// Retries over the stepper's life.
    pub total: u64,
}

impl Retries {
    /// Buffers for a system of `dof` coordinates.
    pub(crate) fn new(max_halvings: u32, dof: usize) -> Self {
        Self {
            max_halvings,
            backup: State {
                x: vec![0.0; dof],
                v: vec![0.0; dof],
                t: 0.0,
            },
            total: 0,
        }
    }

    /// A full step of `dt` through `method`, with retries; on failure the state is restored.
    pub(crate) fn step(
        &mut self,
        method: &mut dyn ImplicitAttempt,
        system: &System,
        state: &mut State,
        dt: f64,
    ) -> Result<StepReport, StepError> {
        check_step(system, state, dt)?;
        if system.dof() != self.backup.x.len() {
            return Err(StepError::DimensionMismatch {
                what: "system (the stepper was set up for another one)",
                expected: self.backup.x.len(),
                found: system.dof(),
            });
        }
        self.backup.clone_from(state);
        let mut report = StepReport::default();
        let t_end = state.t + dt;
        match self.advance(method, system, state, dt, 0, &mut report) {
            Ok(()) => {
                state.t = t_end; // the halves may not sum to dt exactly
                Ok(report)
            }
            Err(e) => {
                state.clone_from(&self.backup);
                Err(StepError::SolveFailed {
                    t: state.t,
                    dt,
                    retries: report.rejected_steps as usize,
                    reason: e.to_string(),
                })
            }
        }
    }

    fn advance(
        &mut self,
        method: &mut dyn ImplicitAttempt,
        system: &System,
        state: &mut State,
        h: f64,
        depth: u32,
        report: &mut StepReport,
    ) -> Result<(), NewtonError> {
        match method.attempt(system, state, h) {
            Ok(iters) => {
                report.newton_iterations += iters;
                Ok(())
            }
            Err(_) if depth < self.max_halvings => {
                report.rejected_steps += 1;
                self.total += 1;
                self.advance(method, system, state, 0.5 * h, depth + 1, report)?;
                self.advance(method, system, state, 0.5 * h, depth + 1, report)
            }
            Err(e) => Err(e),
        }
    }
}
