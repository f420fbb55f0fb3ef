//! Work bounds: the most steps a sweep (or a command made of runs) may take, part by part,
//! counted before the first run, so an absurd request is refused instead of run.
use crate::error::PrecisionError;
use crate::frame_budget::{
    BudgetCandidate, FRAME_RATE, PROBE_FRAMES, REFERENCE_STEPS_PER_FRAME, RUN_TIME,
};
use crate::sweep::{start_dt, SweepOptions, ITERATING_START_DT, ITERATION_SWEEP};
use timestep_integrators::{readable_number, steps_to_cover, Integrator};
use timestep_scenes::Scene;
use timestep_stability::{
    analyse, predicted_dt, search_step_bound, smallest_limit, Limit, ModeAnalysis,
};

/// One part of a [`WorkBound`]: what it is and its most steps.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkPart {
    /// What the part is, e.g. `the sweep of rk4 (8 dts)`.
    pub what: String,
    /// Its most steps.
    pub steps: f64,
}

/// The most steps of a piece of work, part by part.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WorkBound {
    /// The parts, in the order the work does them.
    pub parts: Vec<WorkPart>,
}

impl WorkBound {
    /// Add a part of at most `steps` steps.
    pub fn add(&mut self, what: impl Into<String>, steps: f64) {
        self.parts.push(WorkPart {
            what: what.into(),
            steps,
        });
    }

    /// Add every part of `other`, each named `{prefix}: {part}`.
    pub fn extend(&mut self, prefix: &str, other: WorkBound) {
        for p in other.parts {
            self.add(format!("{prefix}: {}", p.what), p.steps);
        }
    }

    /// The most steps in all (NaN when a part is NaN).
    pub fn total(&self) -> f64 {
        self.parts.iter().map(|p| p.steps).sum()
    }

    /// The part with the most steps.
    pub fn largest(&self) -> Option<&WorkPart> {
        self.parts.iter().max_by(|a, b| a.steps.total_cmp(&b.steps))
    }

    /// `Ok` when the total is at most `limit`; else [`PrecisionError::TooManySteps`] naming
    /// `work` and its largest part.
    pub fn check(&self, work: &str, limit: usize) -> Result<(), PrecisionError> {
        let steps = self.total();
        if steps <= limit as f64 {
            return Ok(());
        }
        let (largest, largest_steps) = self
            .largest()
            .map_or((String::new(), steps), |p| (p.what.clone(), p.steps));
        Err(PrecisionError::TooManySteps {
            work: work.to_string(),
            steps,
            limit,
            largest,
            largest_steps,
        })
    }
}

/// Steps of one fixed-dt run from `t_start` to `t_end` at `dt`, as `planned_steps` counts
/// them, without a limit ([`steps_to_cover`]).
pub fn run_step_bound(t_start: f64, t_end: f64, dt: f64) -> f64 {
    steps_to_cover(t_end - t_start, dt)
}

/// Most steps of the points of one fixed-dt sweep over `dts`: each point one run for the
/// error and `repeats` timed runs.
fn points_bound(scene: &Scene, t_end: f64, dts: &[f64], opts: &SweepOptions) -> f64 {
    let runs = 1.0 + opts.repeats as f64;
    dts.iter()
        .map(|&dt| runs * run_step_bound(scene.initial.t, t_end, dt))
        .sum()
}

/// The smallest first dt (s) the sweep of `method` on `scene` (its mode `analysis`) can
/// have once its stable dt is measured, known before the measurement: `start_dt` of the
/// smallest limit its search can report (`smallest_limit`); one frame for XPBD and
/// projective dynamics, which start there.
pub fn lowest_start_dt(
    scene: &Scene,
    analysis: &ModeAnalysis,
    method: &dyn Integrator,
    opts: &SweepOptions,
) -> Result<f64, PrecisionError> {
    if method.iterations().is_some() {
        return Ok(ITERATING_START_DT.min(opts.max_dt));
    }
    let predicted = predicted_dt(method, analysis.omega_max, analysis.zeta)?;
    let floor = smallest_limit(scene, predicted, analysis.omega_max, &opts.measure);
    Ok(start_dt(
        Limit::Finite(floor),
        opts.start_factor,
        opts.max_dt,
    ))
}

/// The halvings of a sweep from `start`, `opts.points` of them.
pub fn halvings(start: f64, opts: &SweepOptions) -> Vec<f64> {
    (0..opts.points)
        .map(|k| start / 2f64.powi(k as i32))
        .collect()
}

/// Most steps [`sweep`](crate::sweep) may take on `scene` with `methods` and `opts`, counted
/// before any run: the stable-dt searches (their bound, `search_step_bound`), the reference
/// ([`ReferenceOptions::step_bound`](crate::ReferenceOptions::step_bound)), and every dt
/// point, each at the smallest dt its sweep can reach (a method's measured limit is at least
/// its search's floor, `smallest_limit`). The embedded pairs' tolerance runs are not
/// counted: their steps are not known ahead (each stops at its attempt limit).
pub fn sweep_bound(
    scene: &Scene,
    methods: &[Box<dyn Integrator>],
    opts: &SweepOptions,
) -> Result<WorkBound, PrecisionError> {
    let t_end = opts.validate(scene)?;
    let mut bound = WorkBound::default();
    let t = |x: f64| readable_number(x);
    bound.add(
        format!("the rk4 reference to t_end = {} s", t(t_end)),
        opts.reference.step_bound(scene, t_end)?,
    );
    let analysis = match opts.dts {
        Some(_) => None,
        None => Some(analyse(scene)?),
    };
    for method in methods {
        let name = method.info().name;
        let dts = match (&opts.dts, &analysis) {
            (Some(dts), _) => dts.iter().copied().take(opts.points).collect(),
            (None, Some(a)) => {
                let predicted = predicted_dt(method.as_ref(), a.omega_max, a.zeta)?;
                let search = search_step_bound(scene, predicted, a.omega_max, &opts.measure);
                bound.add(format!("the stable-dt search of {name}"), search);
                halvings(lowest_start_dt(scene, a, method.as_ref(), opts)?, opts)
            }
            (None, None) => unreachable!("the analysis is made when the dts are not given"),
        };
        bound.add(
            format!(
                "the sweep of {name} ({} dts to t_end = {} s)",
                dts.len(),
                t(t_end)
            ),
            points_bound(scene, t_end, &dts, opts),
        );
        if method.acceleration().is_some() && opts.dts.is_none() {
            let dts = [ITERATING_START_DT; ITERATION_SWEEP.len()];
            bound.add(
                format!("the iteration sweep of {name}"),
                points_bound(scene, t_end, &dts, opts),
            );
        }
    }
    Ok(bound)
}

/// The steps of [`frame_budget`](crate::frame_budget) on `scene` with `candidates`, before
/// any run: the rk4 reference and every candidate, each from the scene's start to
/// [`RUN_TIME`] at its steps per frame of a [`FRAME_RATE`] frame.
pub fn frame_budget_bound(scene: &Scene, candidates: &[BudgetCandidate]) -> WorkBound {
    let steps = |per_frame: usize| {
        run_step_bound(
            scene.initial.t,
            RUN_TIME,
            1.0 / (FRAME_RATE * per_frame as f64),
        )
    };
    let mut bound = WorkBound::default();
    bound.add(
        format!("the rk4 reference x{REFERENCE_STEPS_PER_FRAME}"),
        steps(REFERENCE_STEPS_PER_FRAME),
    );
    // Each candidate's probe (PROBE_FRAMES frames) and its full run.
    let probe = |per_frame: usize| per_frame as f64 * PROBE_FRAMES as f64;
    for c in candidates {
        let per_frame = c.steps_per_frame;
        bound.add(c.label.clone(), steps(per_frame) + probe(per_frame));
    }
    bound
}
