//! dt sweeps: every method from 0.9 x its measured stable dt, halving, each point timed.
use crate::error::PrecisionError;
use crate::reference::{energy_error, position_error, Reference, ReferenceOptions};
use crate::run::{run_adaptive_once, run_once};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;
use timestep_integrators::{by_name_configured, embedded_pair, Integrator, MethodSettings};
use timestep_scenes::Scene;
use timestep_stability::{dt_limits, Limit, MeasureOptions};

/// How a sweep is run.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOptions {
    /// End time (s); `None`: the scene's `t_end`.
    pub t_end: Option<f64>,
    /// A run whose time (s) exceeds this ends its method's sweep (default 5 s).
    pub budget: f64,
    /// Timed runs per point, after the untimed run that gives the error; the median is kept
    /// (default 3). A point whose first run takes over `slow_run` is timed by that run alone.
    pub repeats: usize,
    /// Runs longer than this (s) are not repeated (default 1 s).
    pub slow_run: f64,
    /// Points per method when the budget allows (default 8).
    pub points: usize,
    /// Fraction of the measured stable dt the sweep starts at (default 0.9).
    pub start_factor: f64,
    /// Largest starting dt (s) (default 1/30 s); also the start of a method whose limit is
    /// "inf" or 0.
    pub max_dt: f64,
    /// Fixed dts (s) for every method instead of halving from the stable dt (no stable-dt
    /// measurement then; `points` and the budget still apply).
    pub dts: Option<Vec<f64>>,
    /// How the stable dt is measured (the options of `timestep dt-limit`).
    pub measure: MeasureOptions,
    /// How the reference is made.
    pub reference: ReferenceOptions,
    /// Where the reference is cached (`--out`); `None`: not cached.
    pub cache_dir: Option<PathBuf>,
    /// Embedded pairs (`bs3`, `dopri5`, `tsit5`) swept over `tolerances` instead of dts,
    /// after the methods (default none).
    pub pairs: Vec<String>,
    /// Tolerances `rtol = atol` of the pairs' sweeps, loosest first (default [`TOLERANCES`]).
    pub tolerances: Vec<f64>,
    /// Most steps the sweep may take, counted before any run by
    /// [`sweep_bound`](crate::sweep_bound) (default 1e9, `DEFAULT_MAX_STEPS`); more is
    /// [`PrecisionError::TooManySteps`].
    pub max_steps: usize,
}

/// Default tolerances of a pair's sweep: `rtol = atol = 1e-2, 1e-3, ..., 1e-8`.
pub const TOLERANCES: [f64; 7] = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8];

impl Default for SweepOptions {
    fn default() -> Self {
        Self {
            t_end: None,
            budget: 5.0,
            repeats: 3,
            slow_run: 1.0,
            points: 8,
            start_factor: 0.9,
            max_dt: 1.0 / 30.0,
            dts: None,
            measure: MeasureOptions::default(),
            reference: ReferenceOptions::default(),
            cache_dir: None,
            pairs: Vec::new(),
            tolerances: TOLERANCES.to_vec(),
            max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
        }
    }
}

impl SweepOptions {
    /// Check every field against `scene`; returns the end time (s).
    pub fn validate(&self, scene: &Scene) -> Result<f64, PrecisionError> {
        let invalid = |option, expected, value| PrecisionError::InvalidOption {
            option,
            expected,
            value,
        };
        let positive = |option, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(invalid(option, "a positive finite number", value))
            }
        };
        let t_end = self.t_end.unwrap_or(scene.t_end);
        positive("t_end", t_end)?;
        positive("budget", self.budget)?;
        positive("slow_run", self.slow_run)?;
        positive("start_factor", self.start_factor)?;
        positive("max_dt", self.max_dt)?;
        if self.repeats == 0 {
            return Err(invalid("repeats", "a whole number >= 1", 0.0));
        }
        if self.points == 0 {
            return Err(invalid("points", "a whole number >= 1", 0.0));
        }
        for &dt in self.dts.iter().flatten() {
            positive("dts", dt)?;
        }
        for &tol in &self.tolerances {
            positive("tolerances", tol)?;
        }
        for name in &self.pairs {
            if embedded_pair(name).is_none() {
                return Err(PrecisionError::InvalidOption {
                    option: "pairs",
                    expected: "the name of an embedded pair (bs3, dopri5, tsit5)",
                    value: f64::NAN,
                });
            }
        }
        self.reference.validate(t_end)?;
        Ok(t_end)
    }
}

/// First dt (s) of the sweeps of XPBD and projective dynamics: one 60 fps frame.
pub const ITERATING_START_DT: f64 = 1.0 / 60.0;

/// Iterations of projective dynamics' second sweep, at [`ITERATING_START_DT`].
pub const ITERATION_SWEEP: [usize; 7] = [1, 2, 5, 10, 20, 50, 100];

/// One measured point of a sweep (one row of `points.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Point {
    /// Method name.
    pub method: String,
    /// Step (s); for a tolerance point the mean accepted step, `t_end / steps`.
    pub dt: f64,
    /// Steps taken (accepted steps for a tolerance point).
    pub steps: usize,
    /// Max over particles of the position error at t_end (m); `None` when diverged.
    pub error: Option<f64>,
    /// Relative energy error at t_end, `|E - E_ref| / energy scale`; `None` when diverged.
    pub energy_error: Option<f64>,
    /// Wall time (s) of the whole run, set-up included: median of the timed runs.
    pub seconds: f64,
    /// True when the run met the divergence rule of `timestep run` (never plotted as an error).
    pub diverged: bool,
    /// False when the error is below what the reference resolves (shown apart, not as an error).
    pub resolved: bool,
    /// Relative tolerance of an error-controlled point (`null` for a fixed-dt point).
    #[serde(default)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of an error-controlled point (`null` for a fixed-dt point).
    #[serde(default)]
    pub atol: Option<f64>,
    /// Iterations of a point of projective dynamics' iteration sweep (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iterations: Option<usize>,
}

impl Point {
    /// The error (m) when it can be plotted: not diverged and resolved by the reference.
    pub fn plotted_error(&self) -> Option<f64> {
        self.error.filter(|_| self.resolved && !self.diverged)
    }
}

/// Where a method's sweep started and why.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodStart {
    /// Method name.
    pub method: String,
    /// Measured stable dt (s) as `timestep dt-limit` prints it: a number, `inf`, `0`, `n/a`,
    /// or `fixed` when the sweep used fixed dts.
    pub stable_dt: String,
    /// First dt of the sweep (s).
    pub start_dt: f64,
    /// Points measured.
    pub points: usize,
    /// True when a run exceeded the budget before `points` points.
    pub stopped_early: bool,
}

/// A whole sweep: the reference, every point, and which methods the budget stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkPrecision {
    /// Scene name.
    pub scene: String,
    /// End time (s).
    pub t_end: f64,
    /// The reference every error is measured against.
    pub reference: Reference,
    /// Every point, method by method, dt decreasing.
    pub points: Vec<Point>,
    /// Methods whose sweep a run over the budget ended before `points` points.
    pub stopped_early: Vec<String>,
    /// Each method's start.
    pub starts: Vec<MethodStart>,
    /// The budget (s) and repeats used.
    pub budget: f64,
    /// Timed runs per point.
    pub repeats: usize,
}

/// What a sweep is doing, for progress bars.
#[derive(Debug, Clone, Copy)]
pub enum Progress<'a> {
    /// Measuring the stable dt of every method (untimed, parallel with `parallel`).
    StableDt,
    /// Making (or loading) the reference.
    Reference,
    /// A point is done.
    Point(&'a Point),
}

/// The start dt (s): `factor` x the measured limit, capped at `max_dt`; `max_dt` for "inf", 0
/// or not applicable.
pub fn start_dt(limit: Limit, factor: f64, max_dt: f64) -> f64 {
    match limit {
        Limit::Finite(l) if l > 0.0 => (factor * l).min(max_dt),
        _ => max_dt,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Measure one point: an untimed run for the error (it also warms caches), then `repeats`
/// timed runs, one at a time.
fn measure_point(
    scene: &Scene,
    method: &dyn Integrator,
    dt: f64,
    t_end: f64,
    reference: &Reference,
    opts: &SweepOptions,
) -> Result<Point, PrecisionError> {
    let first = run_once(scene, method, dt, t_end)?;
    let diverged = first.summary.diverged();
    let seconds = if diverged || first.seconds > opts.slow_run {
        first.seconds
    } else {
        let times = (0..opts.repeats)
            .map(|_| run_once(scene, method, dt, t_end).map(|r| r.seconds))
            .collect::<Result<Vec<_>, _>>()?;
        median(times)
    };
    let error = (!diverged).then(|| position_error(reference, &first.state.x));
    let energy = scene.system.total_energy(&first.state);
    Ok(Point {
        method: method.info().name.to_string(),
        dt,
        steps: first.summary.steps,
        error,
        energy_error: (!diverged).then(|| energy_error(reference, energy)),
        seconds,
        diverged,
        resolved: error.map_or(true, |e| e >= reference.resolved_error),
        rtol: None,
        atol: None,
        iterations: None,
    })
}

/// Measure one tolerance point of a pair, as [`measure_point`] does a dt point; a run that
/// stopped on a failure (step floor, rejections) counts as diverged.
fn measure_tolerance_point(
    scene: &Scene,
    method: &timestep_integrators::ExplicitRk,
    tol: f64,
    t_end: f64,
    reference: &Reference,
    opts: &SweepOptions,
) -> Result<Point, PrecisionError> {
    let first = run_adaptive_once(scene, method, tol, t_end)?;
    let diverged = first.summary.diverged();
    let seconds = if diverged || first.seconds > opts.slow_run {
        first.seconds
    } else {
        let times = (0..opts.repeats)
            .map(|_| run_adaptive_once(scene, method, tol, t_end).map(|r| r.seconds))
            .collect::<Result<Vec<_>, _>>()?;
        median(times)
    };
    let error = (!diverged).then(|| position_error(reference, &first.state.x));
    let energy = scene.system.total_energy(&first.state);
    let steps = first.summary.accepted_steps;
    Ok(Point {
        method: method.tableau.name.to_string(),
        dt: (first.state.t - scene.initial.t) / steps.max(1) as f64,
        steps,
        error,
        energy_error: (!diverged).then(|| energy_error(reference, energy)),
        seconds,
        diverged,
        resolved: error.map_or(true, |e| e >= reference.resolved_error),
        rtol: Some(tol),
        atol: Some(tol),
        iterations: None,
    })
}

/// Sweep every method in `methods` on `scene` (see [`SweepOptions`]).
pub fn sweep(
    scene: &Scene,
    methods: &[Box<dyn Integrator>],
    opts: &SweepOptions,
) -> Result<WorkPrecision, PrecisionError> {
    sweep_with_progress(scene, methods, opts, &mut |_| {})
}

/// [`sweep`], calling `progress` as it goes.
pub fn sweep_with_progress(
    scene: &Scene,
    methods: &[Box<dyn Integrator>],
    opts: &SweepOptions,
    progress: &mut dyn FnMut(Progress),
) -> Result<WorkPrecision, PrecisionError> {
    let t_end = opts.validate(scene)?;
    crate::sweep_bound(scene, methods, opts)?
        .check(&format!("work-precision of {}", scene.name), opts.max_steps)?;
    let plans = plan_dts(scene, methods, opts, progress)?;
    progress(Progress::Reference);
    let reference = Reference::obtain(scene, t_end, opts.cache_dir.as_deref(), &opts.reference)?;
    let mut run = SweepRun {
        scene,
        t_end,
        reference: &reference,
        opts,
        progress,
        points: Vec::new(),
        starts: Vec::new(),
        stopped_early: Vec::new(),
    };
    for (method, (dts, stable_dt)) in methods.iter().zip(plans) {
        run.sweep_dts(method.as_ref(), &dts, stable_dt)?;
        if method.acceleration().is_some() && opts.dts.is_none() {
            run.sweep_iterations(method.as_ref())?;
        }
    }
    for name in &opts.pairs {
        run.sweep_tolerances(name)?;
    }
    let (points, starts, stopped_early) = (run.points, run.starts, run.stopped_early);
    Ok(WorkPrecision {
        scene: scene.name.clone(),
        t_end,
        reference,
        points,
        stopped_early,
        starts,
        budget: opts.budget,
        repeats: opts.repeats,
    })
}

/// Each method's dts and how its start was found: the fixed dts, or halvings from its
/// measured stable dt.
fn plan_dts(
    scene: &Scene,
    methods: &[Box<dyn Integrator>],
    opts: &SweepOptions,
    progress: &mut dyn FnMut(Progress),
) -> Result<Vec<(Vec<f64>, String)>, PrecisionError> {
    if let Some(dts) = &opts.dts {
        let dts: Vec<f64> = dts.iter().copied().take(opts.points).collect();
        return Ok(vec![(dts, "fixed".to_string()); methods.len()]);
    }
    progress(Progress::StableDt);
    let report = dt_limits(scene, methods, &opts.measure, &|_, _| {})?;
    let halving = |limit: Limit| {
        let start = start_dt(limit, opts.start_factor, opts.max_dt);
        (0..opts.points)
            .map(|k| start / 2f64.powi(k as i32))
            .collect()
    };
    // XPBD and projective dynamics have no stability limit to start from (their measured
    // limit is the energy test's): they start at one frame.
    Ok(report
        .methods
        .iter()
        .zip(methods)
        .map(|(m, method)| match method.iterations() {
            Some(_) => (
                halving(Limit::Finite(ITERATING_START_DT / opts.start_factor)),
                m.dt_measured.display(7),
            ),
            None => (halving(m.dt_measured), m.dt_measured.display(7)),
        })
        .collect())
}

/// A sweep under way: the points measured so far, and each method's start.
struct SweepRun<'a, 'p> {
    scene: &'a Scene,
    t_end: f64,
    reference: &'a Reference,
    opts: &'a SweepOptions,
    progress: &'p mut dyn FnMut(Progress),
    points: Vec<Point>,
    starts: Vec<MethodStart>,
    stopped_early: Vec<String>,
}

impl SweepRun<'_, '_> {
    /// Keep `point`; true when its run went over the budget (the method's sweep ends).
    fn keep(&mut self, point: Point) -> bool {
        (self.progress)(Progress::Point(&point));
        let over = point.seconds > self.opts.budget;
        self.points.push(point);
        over
    }

    /// Sweep a fixed-step method over `dts` until a run goes over the budget.
    fn sweep_dts(
        &mut self,
        method: &dyn Integrator,
        dts: &[f64],
        stable_dt: String,
    ) -> Result<(), PrecisionError> {
        let (scene, t_end, reference, opts) = (self.scene, self.t_end, self.reference, self.opts);
        let mut measured = 0;
        let mut stopped = false;
        for (k, &dt) in dts.iter().enumerate() {
            let point = measure_point(scene, method, dt, t_end, reference, opts)?;
            measured += 1;
            if self.keep(point) {
                stopped = k + 1 < dts.len();
                break;
            }
        }
        let name = method.info().name.to_string();
        if stopped {
            self.stopped_early.push(name.clone());
        }
        self.starts.push(MethodStart {
            method: name,
            stable_dt,
            start_dt: dts.first().copied().unwrap_or(f64::NAN),
            points: measured,
            stopped_early: stopped,
        });
        Ok(())
    }

    /// Sweep projective dynamics' iterations at one frame ([`ITERATING_START_DT`]) with its
    /// acceleration: points named `{method} by iterations`, each with its `iterations`.
    fn sweep_iterations(&mut self, method: &dyn Integrator) -> Result<(), PrecisionError> {
        let (scene, t_end, reference, opts) = (self.scene, self.t_end, self.reference, self.opts);
        let name = format!("{} by iterations", method.info().name);
        let mut measured = 0;
        let mut stopped = false;
        for (k, &iterations) in ITERATION_SWEEP.iter().enumerate() {
            let settings = MethodSettings {
                iterations: Some(iterations),
                accelerate: method.acceleration(),
                ..MethodSettings::default()
            };
            let one = by_name_configured(method.info().name, &settings).map_err(|e| {
                PrecisionError::Run {
                    method: name.clone(),
                    dt: ITERATING_START_DT,
                    source: e.into(),
                }
            })?;
            let mut point = measure_point(
                scene,
                one.as_ref(),
                ITERATING_START_DT,
                t_end,
                reference,
                opts,
            )?;
            point.method = name.clone();
            point.iterations = Some(iterations);
            measured += 1;
            if self.keep(point) {
                stopped = k + 1 < ITERATION_SWEEP.len();
                break;
            }
        }
        if stopped {
            self.stopped_early.push(name.clone());
        }
        self.starts.push(MethodStart {
            method: name,
            stable_dt: "iterations".to_string(),
            start_dt: ITERATING_START_DT,
            points: measured,
            stopped_early: stopped,
        });
        Ok(())
    }

    /// Sweep the embedded pair `name` over the tolerances until a run goes over the budget;
    /// its start is the mean dt of its first point.
    fn sweep_tolerances(&mut self, name: &str) -> Result<(), PrecisionError> {
        let (scene, t_end, reference, opts) = (self.scene, self.t_end, self.reference, self.opts);
        let pair = embedded_pair(name).expect("validated");
        let mut measured = 0;
        let mut stopped = false;
        let tolerances: Vec<f64> = opts.tolerances.iter().copied().take(opts.points).collect();
        for (k, &tol) in tolerances.iter().enumerate() {
            let point = measure_tolerance_point(scene, &pair, tol, t_end, reference, opts)?;
            measured += 1;
            let first_dt = point.dt;
            let over = self.keep(point);
            if k == 0 {
                self.starts.push(MethodStart {
                    method: name.to_string(),
                    stable_dt: "tolerance".to_string(),
                    start_dt: first_dt,
                    points: 0,
                    stopped_early: false,
                });
            }
            if over {
                stopped = k + 1 < tolerances.len();
                break;
            }
        }
        if stopped {
            self.stopped_early.push(name.to_string());
        }
        if let Some(s) = self.starts.last_mut().filter(|s| s.method == name) {
            s.points = measured;
            s.stopped_early = stopped;
        }
        Ok(())
    }
}

/// The points of `method` among `points`, in their order.
pub(crate) fn points_of<'a>(
    points: &'a [Point],
    method: &'a str,
) -> impl Iterator<Item = &'a Point> + 'a {
    points.iter().filter(move |p| p.method == method)
}

impl WorkPrecision {
    /// The points of `method`, dt decreasing.
    pub fn method_points<'a>(&'a self, method: &'a str) -> impl Iterator<Item = &'a Point> + 'a {
        points_of(&self.points, method)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_start_is_capped_and_falls_back_to_max_dt() {
        let cap = 1.0 / 30.0;
        assert_eq!(start_dt(Limit::Finite(0.01), 0.9, cap), 0.9 * 0.01);
        assert_eq!(start_dt(Limit::Finite(1.0), 0.9, cap), cap);
        assert_eq!(start_dt(Limit::Finite(0.0), 0.9, cap), cap);
        assert_eq!(start_dt(Limit::Infinite, 0.9, cap), cap);
    }

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0]), 2.5);
    }
}
