//! `advise`'s documented rules (docs/advice.md, "How the advice is made"), against the public
//! API: the retries after an unstable check run (at most `retries`, default 2, then
//! unstable), the cost re-check of Newton methods whose check run is far slower per step than
//! the sampled steps (and not of other methods), `error + check <= tolerance`, and the
//! substeps a miss suggests, `ceil(k (error / tolerance)^(1/order))`.
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;
use timestep_advice::{advise_with, AdviceOptions, Verdict, COST_RECHECK_FACTOR};
use timestep_integrators::{
    by_name, EvalStats, Integrator, IntegratorError, LinearSolverChoice, MethodInfo, StepError,
    StepReport, Stepper,
};
use timestep_model::{State, System};
use timestep_scenes::builtin;

#[test]
fn an_unstable_finalist_is_retried_at_most_retries_times_then_unstable() {
    // docs/stability.md: implicit midpoint on cloth-16 is unstable at 1/60 s, stable at 1/120.
    assert_eq!(AdviceOptions::default().retries, 2, "docs: at most twice");
    let scene = builtin("cloth-16").unwrap();
    for (retries, verdict, substeps) in [(0, Verdict::Unstable, 1), (1, Verdict::Recommended, 2)] {
        let options = AdviceOptions {
            retries,
            ..AdviceOptions::default()
        };
        let im = by_name("implicit-midpoint").unwrap();
        let advice = advise_with(&scene, &[im], &options).unwrap();
        let c = &advice.candidates[0];
        assert_eq!(
            (c.verdict, c.substeps),
            (verdict, substeps),
            "retries {retries}: {c:?}"
        );
        assert!(c.confirmation.is_some(), "{c:?}");
    }
}

/// Backward Euler whose check run is slow: every stepper after the first one made on a scene
/// (the first measures the step cost) sleeps 2 ms a step. `newton: false` hides its linear
/// solver, so the advice takes it for a method whose steps cost the same all run.
struct SlowCheckRun {
    inner: Box<dyn Integrator>,
    newton: bool,
    scene_inits: AtomicUsize,
}

impl Integrator for SlowCheckRun {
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
        // The stability probe's oscillator has two particles (dof 6); the scene more.
        let slow = system.dof() > 6 && self.scene_inits.fetch_add(1, Ordering::SeqCst) > 0;
        Ok(Box::new(SlowStepper {
            inner: self.inner.init(system)?,
            slow,
        }))
    }
}

struct SlowStepper {
    inner: Box<dyn Stepper>,
    slow: bool,
}

impl Stepper for SlowStepper {
    fn step(
        &mut self,
        system: &System,
        state: &mut State,
        dt: f64,
    ) -> Result<StepReport, StepError> {
        if self.slow {
            std::thread::sleep(Duration::from_millis(2));
        }
        self.inner.step(system, state, dt)
    }
    fn stats(&self) -> EvalStats {
        self.inner.stats()
    }
}

#[test]
fn a_newton_method_whose_check_run_is_slower_is_costed_at_the_check_run() {
    let scene = builtin("chain-4").unwrap();
    for newton in [true, false] {
        let method = SlowCheckRun {
            inner: by_name("backward-euler").unwrap(),
            newton,
            scene_inits: AtomicUsize::new(0),
        };
        let methods: Vec<Box<dyn Integrator>> = vec![Box::new(method)];
        let advice = advise_with(&scene, &methods, &AdviceOptions::default()).unwrap();
        let c = &advice.candidates[0];
        assert_eq!(c.verdict, Verdict::Recommended, "{c:?}");
        let check = c
            .confirmation
            .as_ref()
            .expect("a check run")
            .seconds_per_step;
        let step = c.step_seconds.unwrap();
        if newton {
            // Its cost became the check run's (>= 2 ms a step, far above 1.5x the sampled).
            assert_eq!(step, check, "{c:?}");
            assert_eq!(c.cost_per_simulated_second, Some(check / c.dt));
            assert!(c.why.contains("costed at the check run"), "{c:?}");
        } else {
            // Not a Newton method: the sampled cost stays, however slow the check run.
            assert!(check > COST_RECHECK_FACTOR * step, "{c:?}");
            assert!(!c.why.contains("costed at the check run"), "{c:?}");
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
