//! `advise`'s documented rules (docs/advice.md, "How the advice is made"), against the public
//! API: the retries after an unstable check run (at most `retries`, default 2, then
//! unstable), the cost re-check of Newton methods whose run counts far more Newton iterations
//! per step than the calibrated steps (and not of other methods), `error + check <= tolerance`, and the
//! substeps a miss suggests, `ceil(k (error / tolerance)^(1/order))`.
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use timestep_advice::{advise_with, AdviceOptions, Verdict, COST_RECHECK_FACTOR};
use timestep_integrators::{
    by_name, EvalStats, Integrator, IntegratorError, LinearSolverChoice, MethodInfo, StepError,
    StepReport, Stepper,
};
use timestep_model::{State, System};
use timestep_scenes::builtin;

/// The frame of these tests and the longest step the advice's limit search tries at it
/// (`frame / safety`): a search of a method called stable at every dt makes its first run
/// there, the check runs at `frame / substeps`, so a stepper can tell them apart by dt.
const FRAME: f64 = 1.0 / 60.0;

fn search_ceiling() -> f64 {
    FRAME / AdviceOptions::default().safety
}

/// A step of the scene (not of the stability probe's 2-particle oscillator, dof 6) at a dt
/// below the search's ceiling: a step of a cost sample or of a check run.
fn a_scene_step_below_the_ceiling(system: &System, dt: f64) -> bool {
    system.dof() > 6 && dt < 0.99 * search_ceiling()
}

/// Backward Euler that the advice's limit search finds stable (its one run at the ceiling),
/// but that gains 10% kinetic energy in every step of the scene longer than `FRAME / 4`
/// below the ceiling: the check runs at 1 and 2 substeps are unstable, at 4 stable.
struct FailsAboveAQuarterFrame(Box<dyn Integrator>);

impl Integrator for FailsAboveAQuarterFrame {
    fn info(&self) -> MethodInfo {
        self.0.info()
    }
    fn order(&self) -> u32 {
        self.0.order()
    }
    fn init(&self, system: &System) -> Result<Box<dyn Stepper>, IntegratorError> {
        Ok(Box::new(FailingStepper(self.0.init(system)?)))
    }
}

struct FailingStepper(Box<dyn Stepper>);

impl Stepper for FailingStepper {
    fn step(
        &mut self,
        system: &System,
        state: &mut State,
        dt: f64,
    ) -> Result<StepReport, StepError> {
        let report = self.0.step(system, state, dt)?;
        if a_scene_step_below_the_ceiling(system, dt) && dt > 1.0001 * FRAME / 4.0 {
            // Energy growth the check run's test sees; finite for the cost samples' steps.
            for v in state.v.iter_mut() {
                *v *= 1.05;
            }
        }
        Ok(report)
    }
    fn stats(&self) -> EvalStats {
        self.0.stats()
    }
}

#[test]
fn an_unstable_finalist_is_retried_at_most_retries_times_then_unstable() {
    assert_eq!(AdviceOptions::default().retries, 2, "docs: at most twice");
    let scene = builtin("chain-4").unwrap();
    for (retries, verdict, substeps) in [
        (0, Verdict::Unstable, 1),
        (1, Verdict::Unstable, 2),
        (2, Verdict::Recommended, 4),
    ] {
        let options = AdviceOptions {
            retries,
            frame: FRAME,
            ..AdviceOptions::default()
        };
        let method: Box<dyn Integrator> =
            Box::new(FailsAboveAQuarterFrame(by_name("backward-euler").unwrap()));
        let advice = advise_with(&scene, &[method], &options).unwrap();
        let c = &advice.candidates[0];
        assert_eq!(
            (c.verdict, c.substeps),
            (verdict, substeps),
            "retries {retries}: {c:?}"
        );
        assert!(c.confirmation.is_some(), "{c:?}");
    }
}

/// Backward Euler whose later runs count more Newton iterations: the steppers of the scene
/// that step below the search's ceiling, after the first (the cost sample), report
/// [`EXTRA_ITERATIONS`] more per step. `newton: false` hides its linear solver, so the advice
/// takes it for a method whose steps do the same work all run.
struct MoreIterationsLater {
    inner: Box<dyn Integrator>,
    newton: bool,
    sampled_or_checked: Arc<AtomicUsize>,
}

/// Newton iterations per step a later run counts beyond backward Euler's own.
const EXTRA_ITERATIONS: u64 = 3;

impl Integrator for MoreIterationsLater {
    fn info(&self) -> MethodInfo {
        self.inner.info()
    }
    fn order(&self) -> u32 {
        self.inner.order()
    }
    fn linear_solver(&self) -> Option<LinearSolverChoice> {
        self.inner.linear_solver().filter(|_| self.newton)
    }
    fn init(&self, system: &System) -> Result<Box<dyn Stepper>, IntegratorError> {
        Ok(Box::new(CountingStepper {
            inner: self.inner.init(system)?,
            seen: Arc::clone(&self.sampled_or_checked),
            later: None,
            steps: 0,
        }))
    }
}

struct CountingStepper {
    inner: Box<dyn Stepper>,
    seen: Arc<AtomicUsize>,
    /// Decided at the first step: whether this stepper belongs to a later run.
    later: Option<bool>,
    steps: u64,
}

impl Stepper for CountingStepper {
    fn step(
        &mut self,
        system: &System,
        state: &mut State,
        dt: f64,
    ) -> Result<StepReport, StepError> {
        let seen = &self.seen;
        let later = *self.later.get_or_insert_with(|| {
            a_scene_step_below_the_ceiling(system, dt) && seen.fetch_add(1, Ordering::SeqCst) > 0
        });
        self.steps += u64::from(later);
        self.inner.step(system, state, dt)
    }
    fn stats(&self) -> EvalStats {
        let mut stats = self.inner.stats();
        stats.newton_iterations += EXTRA_ITERATIONS * self.steps;
        stats
    }
}

#[test]
fn a_newton_method_whose_run_counts_more_iterations_is_costed_at_the_run() {
    let scene = builtin("chain-4").unwrap();
    for newton in [true, false] {
        let method = MoreIterationsLater {
            inner: by_name("backward-euler").unwrap(),
            newton,
            sampled_or_checked: Arc::new(AtomicUsize::new(0)),
        };
        let methods: Vec<Box<dyn Integrator>> = vec![Box::new(method)];
        let options = AdviceOptions {
            frame: FRAME,
            ..AdviceOptions::default()
        };
        let advice = advise_with(&scene, &methods, &options).unwrap();
        let c = &advice.candidates[0];
        assert_eq!(c.verdict, Verdict::Recommended, "{c:?}");
        let sampled = c.newton_per_step.unwrap();
        assert!(sampled > 0.0, "{c:?}");
        let step = c.step_seconds.unwrap();
        assert_eq!(c.cost_per_simulated_second, Some(step / c.dt));
        if newton {
            // The energy-ledger run counted EXTRA_ITERATIONS more per step: above 1.5x.
            let run = c.run.expect("a run beside the check run");
            assert!(run.newton_per_step > COST_RECHECK_FACTOR * sampled, "{c:?}");
            // (The run's own iterations also differ: it starts from rest, the sample after
            // two warm-up steps.)
            let extra = run.newton_per_step - sampled;
            assert!(extra >= EXTRA_ITERATIONS as f64 - 0.5, "{extra} {c:?}");
            assert!(c.why.contains("costed at the run's iterations"), "{c:?}");
        } else {
            // Not a Newton method: no run is needed and the calibrated cost stays.
            assert!(c.run.is_none(), "{c:?}");
            assert!(!c.why.contains("costed at the run"), "{c:?}");
        }
    }
}

#[test]
fn within_the_tolerance_means_error_plus_check_and_a_miss_suggests_substeps() {
    let scene = builtin("chain-4").unwrap();
    let tolerance = 1e-3;
    let options = AdviceOptions {
        frame: 0.05,
        tolerance: Some(tolerance),
        ..AdviceOptions::default()
    };
    let methods: Vec<Box<dyn Integrator>> = timestep_integrators::registry();
    let advice = advise_with(&scene, &methods, &options).unwrap();
    let check = advice.accuracy.as_ref().unwrap().reference.check_difference;
    let mut misses = 0;
    for c in &advice.candidates {
        let Some(a) = c.accuracy else { continue };
        assert_eq!(a.within, a.error + check <= tolerance, "{c:?}");
        if matches!(c.verdict, Verdict::TooDissipative | Verdict::TooInaccurate) {
            assert!(!a.within, "{c:?}");
            let needed =
                (c.substeps as f64 * (a.error / tolerance).powf(1.0 / f64::from(c.order))).ceil();
            assert!(
                c.why.contains(&format!("suggests about {needed} substeps")),
                "{}: expected {needed} substeps in {:?}",
                c.method,
                c.why
            );
            misses += 1;
        }
    }
    assert!(misses >= 3, "{:#?}", advice.candidates);
}

/// `heun` alone on chain-4 at a 0.05 s frame and `tolerance`: its accuracy, and the check.
fn heun_at(tolerance: f64) -> (timestep_advice::Candidate, f64) {
    let scene = builtin("chain-4").unwrap();
    let options = AdviceOptions {
        frame: 0.05,
        tolerance: Some(tolerance),
        ..AdviceOptions::default()
    };
    let advice = advise_with(&scene, &[by_name("heun").unwrap()], &options).unwrap();
    let check = advice.accuracy.as_ref().unwrap().reference.check_difference;
    (advice.candidates[0].clone(), check)
}

#[test]
fn an_error_within_the_tolerance_by_less_than_the_check_is_a_miss() {
    // The reference is the same for every tolerance down to 10x its check (no halving: its
    // first check already meets a tenth of the tolerance), so heun's error is the same too.
    let (c, check) = heun_at(1e-3);
    let error = c.accuracy.unwrap().error;
    assert!(error > 1e-3 && check < 1e-6, "{c:?}, check {check:e}");
    // error <= tolerance < error + check: a miss.
    let (c, same_check) = heun_at(error + 0.5 * check);
    assert_eq!(same_check, check);
    let a = c.accuracy.unwrap();
    assert_eq!(a.error, error);
    assert!(!a.within, "{c:?}");
    assert_eq!(c.verdict, Verdict::TooInaccurate, "{c:?}");
    // error + check <= tolerance: within, and the recommendation.
    let (c, _) = heun_at(error + 2.0 * check);
    assert!(c.accuracy.unwrap().within, "{c:?}");
    assert_eq!(c.verdict, Verdict::Recommended, "{c:?}");
}
