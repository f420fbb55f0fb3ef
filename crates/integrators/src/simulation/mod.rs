//! Running a method to `t_end`: one stepping loop (`stepping_loop`) for both schedules, a
//! fixed dt (`fixed`: a controller that always accepts) or error-controlled steps of an
//! embedded pair (`crate::adaptive`), with the work bounds and the divergence watch they
//! share, and [`simulate_scheduled`], the one entry that runs either.
mod bounds;
mod divergence;
mod fixed;
mod schedule;
mod stepping_loop;

pub(crate) use bounds::StepBudget;
pub use bounds::{planned_steps, step_count, steps_to_cover, DEFAULT_MAX_STEPS};
pub(crate) use divergence::is_diverged;
pub use divergence::{DivergenceWatch, ENERGY_RISE_FACTOR};
pub use fixed::{simulate, simulate_observed, ObservedEnergy, RunOptions, RunSummary};
pub use schedule::{
    simulate_scheduled, AdaptiveSchedule, RunPlan, Schedule, ScheduledSummary, Stepping,
};
pub(crate) use stepping_loop::{step_loop, Controller, Tried};
