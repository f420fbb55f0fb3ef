//! Running a method to `t_end`: the schedule (a fixed dt, or error-controlled steps of an
//! embedded pair), the work bounds and the divergence watch both schedules share, and
//! [`simulate_scheduled`], the one entry that runs either.
mod bounds;
mod divergence;
mod fixed;
mod schedule;

pub(crate) use bounds::StepBudget;
pub use bounds::{planned_steps, step_count, DEFAULT_MAX_STEPS};
pub(crate) use divergence::is_diverged;
pub use divergence::{DivergenceWatch, ENERGY_RISE_FACTOR};
pub use fixed::{simulate, simulate_observed, ObservedEnergy, RunOptions, RunSummary};
pub use schedule::{
    simulate_scheduled, AdaptiveSchedule, RunPlan, Schedule, ScheduledSummary, Stepping,
};
