//! What each point of a sweep reports, against the README's promises: errors below 100x the
//! reference check are unresolved and never plotted; the relative energy error is
//! `|E - E_ref| / energy scale` (exact on the oscillator, where forward Euler and heun scale
//! the energy by a known factor per step); the time is the median of `repeats` timed runs
//! after one untimed run, and the timed runs never overlap (a method that sleeps a known time
//! in each run, and records when each run starts and ends).
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};
use timestep_integrators::{
    by_name, EvalStats, Integrator, IntegratorError, MethodInfo, StepError, StepReport, Stepper,
};
use timestep_model::{State, System};
use timestep_precision::{
    run_once, sweep, work_precision_chart, Edge, ReferenceOptions, SweepOptions, WorkPrecision,
};
use timestep_scenes::builtin;

fn oscillator_sweep(methods: &[&str], dts: Vec<f64>, reference: ReferenceOptions) -> WorkPrecision {
    let scene = builtin("oscillator").unwrap();
    let methods: Vec<Box<dyn Integrator>> = methods.iter().map(|m| by_name(m).unwrap()).collect();
    let opts = SweepOptions {
        dts: Some(dts),
        repeats: 1,
        reference,
        ..SweepOptions::default()
    };
    sweep(&scene, &methods, &opts).unwrap()
}

#[test]
fn errors_below_100x_the_check_are_unresolved_and_never_plotted() {
    // A coarse reference (rk4 at 0.05 s, no halving): its check is large enough that rk4's
    // own finer points fall below 100x it.
    let reference = ReferenceOptions {
        dt: Some(0.05),
        max_halvings: 0,
        ..ReferenceOptions::default()
    };
    let dts = (0..6).map(|k| 0.2 / f64::from(1 << k)).collect();
    let wp = oscillator_sweep(&["heun", "rk4"], dts, reference);
    let r = &wp.reference;
    assert_eq!(r.resolved_error, 100.0 * r.check_difference, "{r:?}");
    let (resolved, unresolved): (Vec<_>, Vec<_>) = wp.points.iter().partition(|p| p.resolved);
    assert!(
        !unresolved.is_empty() && !resolved.is_empty(),
        "{:?}",
        wp.points
    );
    for p in &wp.points {
        let e = p.error.expect("nothing diverges here");
        assert_eq!(p.resolved, e >= r.resolved_error, "{p:?} against {r:?}");
        assert_eq!(p.plotted_error().is_some(), p.resolved, "{p:?}");
    }
    // The chart: every resolved error on a line, every unresolved point a bottom-edge flag.
    let chart = work_precision_chart(&wp.points_file());
    let on_lines: usize = chart.series.iter().map(|s| s.points.len()).sum();
    assert_eq!(on_lines, resolved.len());
    assert!(chart
        .series
        .iter()
        .flat_map(|s| &s.points)
        .all(|&(_, e)| e >= r.resolved_error));
    let bottom = chart
        .flagged
        .iter()
        .filter(|f| f.edge == Edge::Bottom)
        .count();
    assert_eq!(
        (bottom, chart.flagged.len()),
        (unresolved.len(), unresolved.len())
    );
}

#[test]
fn the_energy_error_is_relative_to_the_energy_scale_exactly() {
    // Oscillator (m = k = 1, energy 1/2 = its energy scale): one forward Euler step scales the
    // energy by exactly 1 + dt^2, one heun step by 1 + dt^4 / 4; the reference keeps 1/2.
    let dts: Vec<f64> = vec![0.1, 0.05, 0.025];
    let wp = oscillator_sweep(&["forward-euler", "heun"], dts, ReferenceOptions::default());
    assert!(
        (wp.reference.energy - 0.5).abs() < 1e-12,
        "{}",
        wp.reference.energy
    );
    for p in &wp.points {
        let growth = match p.method.as_str() {
            "forward-euler" => p.dt * p.dt,
            _ => p.dt.powi(4) / 4.0,
        };
        let want = (p.steps as f64 * growth.ln_1p()).exp_m1();
        let got = p.energy_error.unwrap();
        // Round-off of the run's energy: about steps x 1e-16 x 1/2.
        assert!(
            (got - want).abs() <= 1e-12 + 1e-9 * want,
            "{} at dt {}: energy error {got:e}, expected {want:e}",
            p.method,
            p.dt
        );
    }
    // On a chain under gravity the scale is the weight times the box diagonal, not the
    // energy: the point's value is |E - E_ref| / that scale of the same run.
    let scene = builtin("chain-4").unwrap();
    let methods: Vec<Box<dyn Integrator>> = vec![by_name("symplectic-euler").unwrap()];
    let opts = SweepOptions {
        dts: Some(vec![1e-3]),
        repeats: 1,
        ..SweepOptions::default()
    };
    let wp = sweep(&scene, &methods, &opts).unwrap();
    let run = run_once(&scene, methods[0].as_ref(), 1e-3, wp.t_end).unwrap();
    let energy = scene.system.total_energy(&run.state);
    let scale = scene.energy_scale();
    assert!((scale - scene.system.total_energy(&scene.initial).abs()).abs() > 0.1 * scale);
    let want = (energy - wp.reference.energy).abs() / scale;
    assert_eq!(wp.points[0].energy_error, Some(want), "scale {scale}");
}

/// Sleeps (ms) of the runs of one point: the untimed run, then the three timed ones. Their
/// median is 40 ms; their mean 120 ms, their smallest 20, their largest 300 (far apart, so a
/// sleep that overshoots by tens of milliseconds on a loaded machine cannot pass for another).
const SLEEPS_MS: [u64; 4] = [0, 20, 300, 40];

/// rk4 whose runs sleep [`SLEEPS_MS`] in turn (at their first step) and record when each
/// starts (set-up) and ends (its last step so far).
struct Sleeping {
    inner: Box<dyn Integrator>,
    runs: AtomicUsize,
    spans: &'static Mutex<Vec<(Instant, Instant)>>,
}

impl Integrator for Sleeping {
    fn info(&self) -> MethodInfo {
        self.inner.info()
    }
    fn order(&self) -> u32 {
        self.inner.order()
    }
    fn init(&self, system: &System) -> Result<Box<dyn Stepper>, IntegratorError> {
        let run = self.runs.fetch_add(1, Ordering::SeqCst);
        let now = Instant::now();
        self.spans.lock().unwrap().push((now, now));
        Ok(Box::new(SleepingStepper {
            inner: self.inner.init(system)?,
            sleep: Some(Duration::from_millis(SLEEPS_MS[run % SLEEPS_MS.len()])),
            spans: self.spans,
            run: self.spans.lock().unwrap().len() - 1,
        }))
    }
}

struct SleepingStepper {
    inner: Box<dyn Stepper>,
    sleep: Option<Duration>,
    spans: &'static Mutex<Vec<(Instant, Instant)>>,
    run: usize,
}

impl Stepper for SleepingStepper {
    fn step(
        &mut self,
        system: &System,
        state: &mut State,
        dt: f64,
    ) -> Result<StepReport, StepError> {
        if let Some(d) = self.sleep.take() {
            std::thread::sleep(d);
        }
        let report = self.inner.step(system, state, dt)?;
        self.spans.lock().unwrap()[self.run].1 = Instant::now();
        Ok(report)
    }
    fn stats(&self) -> EvalStats {
        self.inner.stats()
    }
}

#[test]
fn a_point_takes_the_median_of_repeats_timed_runs_that_never_overlap() {
    static SPANS: Mutex<Vec<(Instant, Instant)>> = Mutex::new(Vec::new());
    let scene = builtin("oscillator").unwrap();
    let sleeping = Sleeping {
        inner: by_name("rk4").unwrap(),
        runs: AtomicUsize::new(0),
        spans: &SPANS,
    };
    let methods: Vec<Box<dyn Integrator>> = vec![Box::new(sleeping)];
    let opts = SweepOptions {
        dts: Some(vec![0.1, 0.05]),
        repeats: 3,
        ..SweepOptions::default()
    };
    let wp = sweep(&scene, &methods, &opts).unwrap();
    let spans = SPANS.lock().unwrap().clone();
    // One untimed run and three timed runs per point.
    assert_eq!(spans.len(), 4 * wp.points.len(), "{spans:?}");
    for p in &wp.points {
        // The median run slept 40 ms; the mean would be 120 or more, the fastest 20, the
        // slowest 300.
        assert!(
            (0.040..0.110).contains(&p.seconds),
            "dt {}: {} s is not the median run's",
            p.dt,
            p.seconds
        );
    }
    // One at a time: each run starts after the one before it ended.
    let mut sorted = spans;
    sorted.sort_by_key(|s| s.0);
    for pair in sorted.windows(2) {
        assert!(pair[1].0 >= pair[0].1, "two runs overlap: {pair:?}");
    }
}
