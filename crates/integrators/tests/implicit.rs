//! Implicit methods on `oscillator`: exact energy factors, conservation, unconditional stability.
mod common;
use common::*;
use timestep_integrators::by_name;

#[test]
fn backward_euler_energy_shrinks_by_one_over_one_plus_w_dt_squared() {
    for (k, dt) in [(1.0, 0.1), (4.0, 0.3), (100.0, 0.5)] {
        // w dt up to 5; at w dt = 1000, x' = x + dt v' cancels to 1e-6 of x and rounding
        // alone exceeds 1e-10 relative (boundedness there is tested below).
        let (system, mut state) = oscillator(k, 0.0, 1.0);
        let wdt2 = k * dt * dt;
        let mut stepper = by_name("backward-euler").unwrap().init(&system).unwrap();
        let mut e = system.total_energy(&state);
        for _ in 0..20 {
            stepper.step(&system, &mut state, dt).unwrap();
            let e_next = system.total_energy(&state);
            if e_next < 1e-200 {
                break;
            }
            let ratio = e_next / e;
            let expected = 1.0 / (1.0 + wdt2);
            assert!(
                ((ratio - expected) / expected).abs() < 1e-10,
                "k {k} dt {dt}: {ratio} vs {expected}"
            );
            e = e_next;
        }
        assert!(state.is_finite());
    }
}

#[test]
fn implicit_midpoint_conserves_the_oscillators_energy() {
    for dt in [0.1, 1.0, 10.0] {
        let (system, mut state) = oscillator(1.0, 0.0, 1.0);
        let mut stepper = by_name("implicit-midpoint").unwrap().init(&system).unwrap();
        for _ in 0..1000 {
            stepper.step(&system, &mut state, dt).unwrap();
            let e = system.total_energy(&state);
            assert!(((e - 0.5) / 0.5).abs() < 1e-10, "dt {dt}: energy {e}");
        }
    }
}

#[test]
fn implicit_methods_stay_bounded_at_huge_w_dt() {
    for name in [
        "backward-euler",
        "linearized-backward-euler",
        "implicit-midpoint",
        "bdf2",
    ] {
        let (system, mut state) = oscillator(1e6, 0.0, 1.0); // w dt = 1000
        let mut stepper = by_name(name).unwrap().init(&system).unwrap();
        let e0 = system.total_energy(&state);
        for _ in 0..200 {
            stepper.step(&system, &mut state, 1.0).unwrap();
            assert!(
                system.total_energy(&state) <= e0 * (1.0 + 1e-9),
                "{name} gained energy"
            );
        }
    }
}

#[test]
fn bdf2_in_free_fall_has_exact_velocities_and_the_closed_form_position_error() {
    // Under gravity alone (a = g) the stage equation is linear, so one Newton step solves
    // it to round-off. The start step is backward Euler: v1 = g h, x1 = g h^2. After it,
    // BDF2 reproduces v = g t exactly: (4 n - (n - 1)) / 3 g h + 2/3 g h = (n + 1) g h.
    // The position error e_n = x_n - g t^2 / 2 then obeys e_(n+1) = (4 e_n - e_(n-1)) / 3
    // (BDF2 is exact on quadratics), with e_0 = 0 and e_1 = E = g h^2 / 2: roots 1 and 1/3,
    // so e_n = 1.5 E (1 - 3^-n) exactly.
    use timestep_model::{Gravity, Particles, State, System};
    let mut system = System::new(Particles::new(vec![2.0], &[]).unwrap());
    system.add_force(Gravity::standard()).unwrap();
    let g = -9.81;
    let mut state = State::at_rest(vec![0.0; 3]).unwrap();
    let mut stepper = by_name("bdf2").unwrap().init(&system).unwrap();
    let h = 0.1;
    let e1 = 0.5 * g * h * h;
    for n in 1..=40 {
        stepper.step(&system, &mut state, h).unwrap();
        let t = n as f64 * h;
        // Round-off: a few ulps of |v| ~ 40 m/s and |x| ~ 80 m, accumulated over 40 steps.
        let v_err = state.v[1] - g * t;
        assert!(v_err.abs() <= 1e-12, "step {n}: velocity error {v_err}");
        let e = state.x[1] - 0.5 * g * t * t;
        let closed_form = 1.5 * e1 * (1.0 - 3f64.powi(-n));
        assert!(
            (e - closed_form).abs() <= 1e-12,
            "step {n}: position error {e}, closed form {closed_form}"
        );
        assert_eq!([state.x[0], state.x[2], state.v[0], state.v[2]], [0.0; 4]);
    }
}

/// Adds NaN to every force once, at the first evaluation with stage time > `after` (s):
/// the Newton solve of that step fails, and its half-step retry succeeds.
struct NanOnce {
    after: f64,
    armed: std::sync::atomic::AtomicBool,
}

impl timestep_model::Force for NanOnce {
    fn name(&self) -> &'static str {
        "nan-once"
    }
    fn validate(&self, _n: usize) -> Result<(), timestep_model::ModelError> {
        Ok(())
    }
    fn add_forces(&self, s: &timestep_model::Snapshot, f: &mut [f64]) {
        use std::sync::atomic::Ordering;
        if s.t > self.after && self.armed.swap(false, Ordering::Relaxed) {
            f.iter_mut().for_each(|a| *a = f64::NAN);
        }
    }
}

#[test]
fn bdf2_takes_a_backward_euler_step_after_a_retry_and_two_step_steps_otherwise() {
    // A BDF2 step without history for its step size (the first step, the step after a
    // half-step retry) is a backward Euler step: bit for bit what BackwardEuler computes
    // from the same state. A step with history is a true two-step step, which differs.
    let h = 0.1;
    let (mut system, mut state) = oscillator(1.0, 0.0, 1.0);
    system
        .add_force(NanOnce {
            after: 0.25,
            armed: true.into(),
        })
        .unwrap();
    let mut bdf2 = by_name("bdf2").unwrap().init(&system).unwrap();
    let backward_euler = by_name("backward-euler").unwrap();
    // Is BDF2's next step from `state` a backward Euler step (bit for bit)?
    let next_is_backward_euler = |stepper: &mut Box<dyn timestep_integrators::Stepper>,
                                  state: &mut timestep_model::State|
     -> (bool, u32) {
        let mut be_state = state.clone();
        let mut be = backward_euler.init(&system).unwrap();
        let report = stepper.step(&system, state, h).unwrap();
        be.step(&system, &mut be_state, h).unwrap();
        (*state == be_state, report.rejected_steps)
    };
    // Steps 1..=5 end at 0.1 ... 0.5 s; step 3 (stage time 0.3 s > 0.25 s) meets the NaN.
    let expected = [
        (true, 0),  // first step: no history
        (false, 0), // history of the same size: BDF2 proper
        (false, 1), // the NaN: retried as two halves (BE, then BDF2 at h/2)
        (true, 0),  // after the retry the history has step h/2, not h: backward Euler
        (false, 0), // history restored: BDF2 proper again
    ];
    for (k, &want) in expected.iter().enumerate() {
        let got = next_is_backward_euler(&mut bdf2, &mut state);
        assert_eq!(got, want, "step {}: (is backward Euler, retries)", k + 1);
    }
    assert_eq!(bdf2.stats().rejected_steps, 1);
}

#[test]
fn bdf2_with_given_history_takes_a_true_two_step_step() {
    // From exact history on the oscillator, one BDF2 step has local error O(dt^3);
    // a backward Euler start step only O(dt^2).
    let dt = 0.01;
    let (system, _) = oscillator(1.0, 0.0, 1.0);
    let exact = |t: f64| timestep_model::State {
        x: vec![0.0, 0.0, 0.0, t.cos(), 0.0, 0.0],
        v: vec![0.0, 0.0, 0.0, -t.sin(), 0.0, 0.0],
        t,
    };
    let mut stepper = by_name("bdf2").unwrap().init(&system).unwrap();
    assert_eq!(stepper.history_len(), 1);
    assert!(stepper.set_previous(&exact(0.0), dt));
    let mut state = exact(dt);
    stepper.step(&system, &mut state, dt).unwrap();
    let two_step_error = (state.x[3] - (2.0 * dt).cos()).abs();
    let mut fresh = by_name("bdf2").unwrap().init(&system).unwrap();
    let mut state = exact(dt);
    fresh.step(&system, &mut state, dt).unwrap();
    let start_error = (state.x[3] - (2.0 * dt).cos()).abs();
    assert!(
        two_step_error < 1e-6 && start_error > 1e-5,
        "{two_step_error} vs {start_error}"
    );
    assert!(!by_name("rk4")
        .unwrap()
        .init(&system)
        .unwrap()
        .set_previous(&exact(0.0), dt));
}
