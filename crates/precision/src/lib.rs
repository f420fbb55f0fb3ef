//! Work-precision of the timestep integrators: how much wall time each method needs for a
//! given accuracy. A converged rk4 reference per scene (cached by the scene's content), the
//! error metric (max over particles of the position error at `t_end`, metres), dt sweeps that
//! start at each method's measured stable dt, the cheapest method per error level, and the
//! charts. Method and definitions: `docs/benchmarks.md` (section Work-precision).
#![warn(missing_docs)]

mod charts;
mod cheapest;
mod error;
mod frame_budget;
mod points;
mod reference;
mod run;
mod scene_hash;
mod step_pool;
mod sweep;
mod work_bound;

pub use charts::{
    error_vs_dt_chart, work_precision_chart, write_error_vs_dt_svg, write_work_precision_svg,
};
pub use cheapest::{cheapest, cheapest_markdown, level_cost, Cheapest, LevelCost, ERROR_LEVELS};
pub use error::{PrecisionError, RunFailure};
pub use frame_budget::{
    candidates_for, frame_budget, frame_budget_markdown, report_candidates, scene_candidates,
    standard_candidates, BudgetBest, BudgetCandidate, BudgetEntry, BudgetVerdict, FrameBudget,
    BUDGETS_MS, ERROR_TIME, FRAME_RATE, PROBE_FRAMES, REFERENCE_STEPS_PER_FRAME, REPORT_CANDIDATES,
    RUN_TIME, STOP_FACTOR, TETHER_SLACKS, TETHER_SUBSTEPS, XPBD_240_FROM_PARTICLES, XPBD_SUBSTEPS,
};
pub use points::{write_outputs, write_outputs_from, PointsFile, ReferenceSummary, OUTPUT_FILES};
pub use reference::{
    cache_path, energy_error, max_particle_distance, position_error, Reference, ReferenceOptions,
    REFERENCE_METHOD, RESOLVED_FACTOR,
};
pub use run::{
    run_adaptive_once, run_once, run_options, run_scene, scene_energy_scale, AdaptiveOutcome,
    RunOutcome, SceneRun,
};
pub use scene_hash::{content_hash, scene_hash};
pub use sweep::{
    start_dt, sweep, sweep_with_progress, MethodStart, Point, Progress, SweepOptions,
    WorkPrecision, ITERATING_START_DT, ITERATION_SWEEP, TOLERANCES,
};
/// The chart types `timestep-charts` draws (re-exported: the charts here return them).
pub use timestep_charts::{Edge, FlaggedPoint, LogLogChart, LogLogSeries};
pub use work_bound::{
    frame_budget_bound, halvings, lowest_start_dt, run_step_bound, sweep_bound, WorkBound, WorkPart,
};

/// The crate README's example, run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
