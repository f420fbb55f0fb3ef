//! `simulate`: the one-pass energy (taken from the next step's force evaluation) and the
//! fused update (kinetic energy, finiteness and rollback buffer from `Stepper::step_into`)
//! give the run the two-pass loop gives, bit for bit, on runs that diverge every way; and the work
//! bounds refuse, before the first step, a dt that cannot advance time and runs longer than
//! `max_steps`. Every test here is bounded in time by construction: the steppers they run
//! fail after a fixed budget of steps, so a broken guard fails the test instead of hanging it.
mod common;

use timestep_integrators::{
    by_name, planned_steps, simulate, RunOptions, RunSummary, StepError, StepIntoReport,
    StepReport, Stepper, ENERGY_RISE_FACTOR,
};
use timestep_model::{Particles, State, System};
use timestep_scenes::builtin;

/// How `simulate` gets at a wrapped stepper.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Way {
    /// The stepper's own `step_into` (the fused update of symplectic Euler).
    Fused,
    /// `step` in place on a copy (the default `step_into`), with the start potential energy.
    InPlace,
    /// `step` in place, the start potential energy hidden: `simulate` computes every energy.
    Hidden,
}

/// Wraps a stepper: reaches it one [`Way`], fails every step from step `fail_at` on,
/// multiplies dt by 1e300 at step `blow_at` (positions overflow to inf while the previous
/// energy is finite), and fails every step after `budget` steps (so no test can run away).
struct Wrapped {
    inner: Box<dyn Stepper>,
    way: Way,
    fail_at: Option<usize>,
    blow_at: Option<usize>,
    budget: usize,
    taken: usize,
}

impl Wrapped {
    fn new(inner: Box<dyn Stepper>, way: Way, fail_at: Option<usize>) -> Self {
        Self {
            inner,
            way,
            fail_at,
            blow_at: None,
            budget: 100_000,
            taken: 0,
        }
    }

    /// Count the step; its dt, or the refusal of a test stepper.
    fn admit(&mut self, t: f64, dt: f64) -> Result<f64, StepError> {
        self.taken += 1;
        if self.taken > self.budget || self.fail_at.is_some_and(|k| self.taken >= k) {
            return Err(StepError::SolveFailed {
                t,
                dt,
                retries: 0,
                reason: format!("test stepper: step {} refused", self.taken),
            });
        }
        Ok(if self.blow_at == Some(self.taken) {
            dt * 1e300
        } else {
            dt
        })
    }
}

impl Stepper for Wrapped {
    fn step(
        &mut self,
        system: &System,
        state: &mut State,
        dt: f64,
    ) -> Result<StepReport, StepError> {
        let dt = self.admit(state.t, dt)?;
        let mut report = self.inner.step(system, state, dt)?;
        if self.way == Way::Hidden {
            report.start_potential_energy = None;
        }
        Ok(report)
    }

    fn step_into(
        &mut self,
        system: &System,
        from: &State,
        to: &mut State,
        dt: f64,
    ) -> Result<StepIntoReport, StepError> {
        if self.way == Way::Fused {
            let dt = self.admit(from.t, dt)?;
            return self.inner.step_into(system, from, to, dt);
        }
        to.clone_from(from);
        Ok(StepIntoReport {
            report: self.step(system, to, dt)?,
            ..StepIntoReport::default()
        })
    }

    fn stats(&self) -> timestep_integrators::EvalStats {
        self.inner.stats()
    }
}

/// The loop `simulate` ran before the one-pass energy: total energy as a second pass after
/// every step, tested at once (kept here as the reference the new loop must reproduce).
fn two_pass_reference(
    system: &System,
    stepper: &mut dyn Stepper,
    state: &mut State,
    options: &RunOptions,
    observe: &mut dyn FnMut(usize, &State),
) -> RunSummary {
    let (dt, t_end) = (options.dt, options.t_end);
    let planned = timestep_integrators::step_count(t_end - state.t, dt);
    let e0 = system.total_energy(state);
    let mut summary = RunSummary {
        steps: 0,
        planned_steps: planned,
        diverged_step: None,
        diverged_time: None,
        non_finite: false,
        energy_initial: e0,
        energy_final: e0,
        energy_max: e0,
        newton_iterations: 0,
        rejected_steps: 0,
        failure: None,
    };
    observe(0, state);
    let mut last_good = state.clone();
    for k in 1..=planned {
        let h = if k == planned { t_end - state.t } else { dt };
        if h <= 0.0 {
            break;
        }
        last_good.clone_from(state);
        match stepper.step(system, state, h) {
            Ok(report) => {
                summary.newton_iterations += u64::from(report.newton_iterations);
                summary.rejected_steps += u64::from(report.rejected_steps);
            }
            Err(err) => {
                state.clone_from(&last_good);
                summary.diverged_step.get_or_insert(k);
                summary.diverged_time.get_or_insert(last_good.t + h);
                summary.failure = Some(err);
                break;
            }
        }
        if k == planned {
            state.t = t_end;
        }
        let energy = system.total_energy(state);
        if !state.is_finite() || !energy.is_finite() {
            state.clone_from(&last_good);
            summary.non_finite = true;
            summary.diverged_step.get_or_insert(k);
            summary.diverged_time.get_or_insert(last_good.t + h);
            break;
        }
        summary.steps = k;
        summary.energy_final = energy;
        summary.energy_max = summary.energy_max.max(energy);
        if let Some(scale) = options.energy_scale {
            if summary.diverged_step.is_none() && energy - e0 > ENERGY_RISE_FACTOR * scale {
                summary.diverged_step = Some(k);
                summary.diverged_time = Some(state.t);
            }
        }
        observe(k, state);
    }
    summary
}

/// Bits of every observed state, in order.
type Trace = Vec<(usize, Vec<u64>)>;

fn bits(k: usize, s: &State) -> (usize, Vec<u64>) {
    let mut b: Vec<u64> = s.x.iter().chain(&s.v).map(|a| a.to_bits()).collect();
    b.push(s.t.to_bits());
    (k, b)
}

/// One run four ways: `simulate` through the stepper's `step_into`, through `step` with
/// its own start energy, with that energy hidden, and the two-pass reference; all four
/// must agree bit for bit.
fn four_ways(
    system: &System,
    initial: &State,
    method: &str,
    options: &RunOptions,
    fail_at: Option<usize>,
    blow_at: Option<usize>,
) -> RunSummary {
    let integrator = by_name(method).unwrap();
    let mut results: Vec<(RunSummary, State, Trace)> = Vec::new();
    let ways = [Way::Fused, Way::InPlace, Way::Hidden, Way::InPlace];
    for (i, way) in ways.into_iter().enumerate() {
        let mut stepper = Wrapped::new(integrator.init(system).unwrap(), way, fail_at);
        stepper.blow_at = blow_at;
        let mut state = initial.clone();
        let mut trace = Trace::new();
        let mut observe = |k: usize, s: &State| trace.push(bits(k, s));
        let summary = if i < 3 {
            simulate(system, &mut stepper, &mut state, options, &mut observe).unwrap()
        } else {
            two_pass_reference(system, &mut stepper, &mut state, options, &mut observe)
        };
        results.push((summary, state, trace));
    }
    let (reference, ref_state, ref_trace) = &results[3];
    for (way, (summary, state, trace)) in ways.iter().zip(&results).take(3) {
        assert_eq!(summary, reference, "{method}, {way:?}");
        assert_eq!(
            bits(0, state),
            bits(0, ref_state),
            "{method}, {way:?}: final state"
        );
        assert!(
            trace == ref_trace,
            "{method}, {way:?}: observed states differ"
        );
    }
    reference.clone()
}

#[test]
fn energy_rise_is_reported_at_the_same_step_as_with_two_passes() {
    // chain-16: symplectic Euler's limit is 3.4657e-3 s (docs/stability.md); 5% past it the
    // energy rises and the run is marked diverged but goes on to t_end.
    let scene = builtin("chain-16").unwrap();
    for (method, dt) in [
        ("symplectic-euler", 3.64e-3),
        ("forward-euler", 2e-3),
        ("heun", 3.3e-3),
    ] {
        let options = RunOptions::new(dt, scene.t_end, Some(scene.energy_scale()));
        let s = four_ways(&scene.system, &scene.initial, method, &options, None, None);
        let k = s
            .diverged_step
            .unwrap_or_else(|| panic!("{method} at {dt} s did not diverge"));
        assert!(
            k > 1 && k < s.planned_steps,
            "{method}: diverged at step {k}"
        );
        // Forward Euler and Heun go on to overflow; symplectic Euler stays finite.
        assert_eq!(
            s.non_finite,
            method != "symplectic-euler",
            "{method}: {s:?}"
        );
        assert!(s.failure.is_none(), "{method}: {s:?}");
    }
}

#[test]
fn a_stable_run_matches_two_passes_to_the_last_step() {
    let scene = builtin("cloth-4").unwrap();
    for method in [
        "symplectic-euler",
        "rk4",
        "midpoint",
        "velocity-verlet",
        "xpbd",
    ] {
        let options = RunOptions::new(1e-3, 0.3, Some(scene.energy_scale()));
        let s = four_ways(&scene.system, &scene.initial, method, &options, None, None);
        assert!(
            !s.diverged() && s.steps == s.planned_steps,
            "{method}: {s:?}"
        );
    }
}

#[test]
fn a_blow_up_stops_at_the_first_non_finite_energy_like_two_passes() {
    // Forward Euler on the unit oscillator at dt = 1 grows by sqrt(2) per step: positions
    // pass 1.9e154, where the energy k x^2 / 2 overflows while the state is still finite,
    // long before they overflow. The run stops there and keeps the state before it.
    let (system, initial) = common::oscillator(1.0, 0.0, 1.0);
    let options = RunOptions::new(1.0, 5000.0, Some(0.5));
    let s = four_ways(&system, &initial, "forward-euler", &options, None, None);
    assert!(s.non_finite, "{s:?}");
    // E_k = 2^k / 2 passes E0 + 10 * 0.5 = 5.5 J at k = 4; it overflows f64 (2^1024) at
    // k = 1025, where the run stops with the state of step 1024 (finite, |x| < 2^513).
    assert_eq!(s.diverged_step, Some(4));
    assert!(
        (1020..1030).contains(&s.steps),
        "stopped after step {}",
        s.steps
    );
    assert!(s.energy_final.is_finite() && s.energy_final > 1e300);
}

#[test]
fn a_failed_step_after_the_energy_rise_is_reported_like_two_passes() {
    let scene = builtin("chain-16").unwrap();
    let options = RunOptions::new(3.64e-3, scene.t_end, Some(scene.energy_scale()));
    let rise = four_ways(
        &scene.system,
        &scene.initial,
        "symplectic-euler",
        &options,
        None,
        None,
    );
    let k = rise.diverged_step.unwrap();
    for fail_at in [1, 2, k, k + 1, k + 5] {
        let s = four_ways(
            &scene.system,
            &scene.initial,
            "symplectic-euler",
            &options,
            Some(fail_at),
            None,
        );
        assert!(
            s.failure.is_some() && s.steps == fail_at - 1,
            "fail at {fail_at}: {s:?}"
        );
        assert_eq!(s.diverged_step, Some(fail_at.min(k)));
    }
}

#[test]
fn a_symplectic_euler_blow_up_stops_at_the_first_non_finite_energy_like_two_passes() {
    // Symplectic Euler on the unit oscillator at dt = 2.5 (past w dt = 2): the amplification
    // matrix [[1 - h^2, h], [-h, 1]] has eigenvalues -4 and -1/4, so |x| grows 4x per step
    // and the energy overflows (|x| near 1.3e154, about step 256) long before the state.
    let (system, initial) = common::oscillator(1.0, 0.0, 1.0);
    let options = RunOptions::new(2.5, 5000.0, Some(0.5));
    let s = four_ways(&system, &initial, "symplectic-euler", &options, None, None);
    assert!(s.non_finite, "{s:?}");
    assert!(s.diverged_step.is_some_and(|k| k < 5), "{s:?}");
    assert!(
        (250..262).contains(&s.steps),
        "stopped after step {}",
        s.steps
    );
    assert!(s.energy_final.is_finite() && s.energy_final > 1e300);
}

#[test]
fn a_state_that_overflows_rolls_back_to_the_step_before_like_two_passes() {
    // At step `blow` the stepper takes dt x 1e300: positions overflow to inf, through the
    // fused update (symplectic Euler) and through `step` (the others). On chain-16 the
    // energy of that state is not finite either; a free particle with no force keeps a
    // finite energy (1/2 m v^2, no potential) at x = inf, so there only the state check
    // stops the run.
    let chain = builtin("chain-16").unwrap();
    let free = System::new(Particles::new(vec![1.0], &[]).unwrap());
    let flying = State::new(vec![0.0; 3], vec![1e12, 0.0, 0.0]).unwrap();
    let cases = [
        (&chain.system, &chain.initial, Some(chain.energy_scale())),
        (&free, &flying, Some(1.0)),
    ];
    for (system, initial, scale) in cases {
        let options = RunOptions::new(1e-3, 0.5, scale);
        for method in [
            "symplectic-euler",
            "forward-euler",
            "rk4",
            "velocity-verlet",
        ] {
            for blow in [1, 2, 7] {
                let s = four_ways(system, initial, method, &options, None, Some(blow));
                assert!(s.non_finite, "{method}, blow at {blow}: {s:?}");
                assert_eq!(s.diverged_step, Some(blow), "{method}: {s:?}");
                assert_eq!(s.steps, blow - 1, "{method}: {s:?}");
            }
        }
    }
}

#[test]
fn fused_step_into_is_the_step_with_kinetic_energy_and_finiteness() {
    for method in ["symplectic-euler", "xpbd"] {
        fused_step_into(method);
    }
}

/// `method`'s `step_into` against its `step`, with the kinetic energy and finiteness it
/// reports (both override it: one pass over the particles reads and checks them).
fn fused_step_into(method: &str) {
    // cloth-4 has two pinned corners (infinite mass, left out of the kinetic energy).
    let scene = builtin("cloth-4").unwrap();
    let system = &scene.system;
    let integrator = by_name(method).unwrap();
    let (mut in_place, mut into) = (
        integrator.init(system).unwrap(),
        integrator.init(system).unwrap(),
    );
    let mut state = scene.initial.clone();
    // `to` starts empty: step_into sizes it.
    let mut to = State::default();
    for _ in 0..20 {
        let from = state.clone();
        let expected = in_place.step(system, &mut state, 1e-3).unwrap();
        let got = into.step_into(system, &from, &mut to, 1e-3).unwrap();
        assert_eq!(bits(0, &to), bits(0, &state), "{method}: the new state");
        assert_eq!(got.report, expected);
        let kinetic = got.start_kinetic_energy.expect("measured");
        assert_eq!(kinetic.to_bits(), system.kinetic_energy(&from).to_bits());
        assert_eq!(got.end_finite, Some(true));
    }
    // A velocity of 1e308 m/s over a step of 1e6 s moves its particle off to infinity (and
    // its kinetic energy is inf too, bit for bit as `System::kinetic_energy` has it).
    let mut from = state.clone();
    from.v[3 * 5] = 1e308;
    let got = into.step_into(system, &from, &mut to, 1e6).unwrap();
    assert_eq!(got.end_finite, Some(false));
    assert!(!to.x[3 * 5].is_finite() && !to.is_finite());
    assert_eq!(
        got.start_kinetic_energy.unwrap().to_bits(),
        system.kinetic_energy(&from).to_bits()
    );
    // A NaN velocity: the new velocity and position are NaN.
    from.v[3 * 5] = f64::NAN;
    let got = into.step_into(system, &from, &mut to, 1e-3).unwrap();
    assert_eq!(got.end_finite, Some(false));
    assert!(to.v[3 * 5].is_nan());
}

#[test]
fn explicit_steppers_report_the_start_energy_bit_for_bit() {
    let scene = builtin("cloth-4").unwrap();
    for method in [
        "forward-euler",
        "symplectic-euler",
        "heun",
        "midpoint",
        "rk4",
    ] {
        let mut stepper = by_name(method).unwrap().init(&scene.system).unwrap();
        let mut state = scene.initial.clone();
        for _ in 0..20 {
            let expected = scene.system.potential_energy(&state);
            let report = stepper.step(&scene.system, &mut state, 1e-3).unwrap();
            let got = report.start_potential_energy.expect(method);
            assert_eq!(got.to_bits(), expected.to_bits(), "{method}");
        }
    }
}

/// Run the unit oscillator with a stepper that fails after 1000 steps: a broken guard
/// ends in `Ok` (a failed run) within milliseconds, never in a hang.
fn bounded_run(
    dt: f64,
    t_end: f64,
    max_steps: usize,
) -> (Result<RunSummary, StepError>, State, State) {
    let (system, initial) = common::oscillator(1.0, 0.0, 1.0);
    let mut stepper = Wrapped::new(
        by_name("rk4").unwrap().init(&system).unwrap(),
        Way::InPlace,
        None,
    );
    stepper.budget = 1000;
    let mut state = initial.clone();
    let options = RunOptions {
        max_steps,
        ..RunOptions::new(dt, t_end, Some(0.5))
    };
    let r = simulate(&system, &mut stepper, &mut state, &options, &mut |_, _| {});
    (r, state, initial)
}

#[test]
fn a_dt_that_cannot_advance_time_is_invalid_dt_before_any_step() {
    let limit = timestep_integrators::DEFAULT_MAX_STEPS;
    for (dt, t_end, at) in [
        (5e-324, 10.0, 10.0),
        (1e-300, 10.0, 10.0),
        (0.1, 1e300, 1e300),
        (1e-17, 1.0, 1.0),
    ] {
        let (r, state, initial) = bounded_run(dt, t_end, limit);
        match r {
            Err(StepError::InvalidDt {
                dt: d,
                at_time: Some(t),
            }) => {
                assert_eq!((d, t), (dt, at));
            }
            other => panic!("dt {dt}, t_end {t_end}: {other:?}"),
        }
        assert_eq!(state, initial, "the state is untouched");
    }
    // The message names dt and the time, readably.
    let e = StepError::InvalidDt {
        dt: 1e-300,
        at_time: Some(10.0),
    }
    .to_string();
    assert_eq!(
        e,
        "time step dt = 1e-300 s is too small to advance time at t = 10 s (t + dt == t in f64)"
    );
    // Just large enough to advance: 1 + 2^-52 != 1.
    assert_eq!(
        planned_steps(0.0, 1.0, f64::EPSILON, usize::MAX).unwrap(),
        1 << 52
    );
    for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            planned_steps(0.0, 1.0, dt, 10),
            Err(StepError::InvalidDt { at_time: None, .. })
        ));
    }
}

#[test]
fn a_run_over_max_steps_is_refused_naming_count_and_limit() {
    let (r, state, initial) = bounded_run(1e-9, 10.0, timestep_integrators::DEFAULT_MAX_STEPS);
    match r {
        Err(StepError::TooManySteps { steps, limit, .. }) => {
            assert_eq!((steps, limit), (1e10, 1_000_000_000));
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(state, initial);
    let e = planned_steps(0.0, 10.0, 0.01, 999).unwrap_err().to_string();
    assert_eq!(e, "the run needs 1000 steps of dt = 0.01 s from t = 0 s to t_end = 10 s, more than the limit of 999 steps (max_steps)");
    // At the limit it runs.
    let (r, _, _) = bounded_run(0.01, 10.0, 1000);
    assert_eq!(r.unwrap().steps, 1000);
    assert!(matches!(
        bounded_run(0.01, 10.0, 999).0,
        Err(StepError::TooManySteps { limit: 999, .. })
    ));
}

/// A value of a velocity or position component: ordinary, huge (its step may overflow), or
/// already non-finite.
fn component() -> impl proptest::strategy::Strategy<Value = f64> {
    use proptest::prelude::*;
    prop_oneof![
        4 => -10.0..10.0f64,
        1 => prop_oneof![Just(1e308), Just(-1e308), Just(f64::MAX)],
        1 => prop_oneof![Just(f64::INFINITY), Just(f64::NEG_INFINITY), Just(f64::NAN)],
    ]
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(256))]

    /// The fused update's finiteness flag and kinetic energy are exactly `State::is_finite`
    /// of the new state and `System::kinetic_energy` of the old one, whatever the values.
    #[test]
    fn symplectic_euler_step_into_flags_exactly_the_non_finite_states(
        picks in proptest::collection::vec((0usize..96, component()), 0..6),
        dt in proptest::prop_oneof![1e-4..1e-2f64, proptest::strategy::Just(1e300)],
    ) {
        let scene = builtin("cloth-4").unwrap();
        let system = &scene.system;
        let mut stepper = by_name("symplectic-euler").unwrap().init(system).unwrap();
        let mut from = scene.initial.clone();
        for (slot, value) in picks {
            let (vec, i) = if slot < 48 { (&mut from.x, slot) } else { (&mut from.v, slot - 48) };
            vec[i] = value;
        }
        let mut to = from.clone();
        let got = stepper.step_into(system, &from, &mut to, dt).unwrap();
        proptest::prop_assert_eq!(got.end_finite, Some(to.is_finite()));
        let kinetic = got.start_kinetic_energy.unwrap();
        proptest::prop_assert_eq!(kinetic.to_bits(), system.kinetic_energy(&from).to_bits());
    }
}
