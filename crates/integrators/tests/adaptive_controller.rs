//! The adaptive controller's documented constants (docs/methods.md, "The PI controller"):
//! Hairer's exponents per pair, the 1e-4 start and floor of the previous error, the first-step
//! heuristic worked out by hand on the oscillator, the last step stretched onto `t_end` rather
//! than leaving a sliver under 0.01 h, and frames that never shorten a step with `bs3` too.
mod common;
use common::oscillator;
use timestep_integrators::{
    embedded_pair, simulate_adaptive, AdaptiveOptions, AdaptiveSummary, Observation, PiController,
    Tolerances,
};
use timestep_model::State;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-14 * b.abs().max(1e-300)
}

#[test]
fn exponents_are_hairers_for_every_pair() {
    // beta2 = 0.04, beta1 = 1/k - 0.75 beta2 with k = q + 1 the order of the estimate.
    for (name, k) in [("bs3", 3.0), ("dopri5", 5.0), ("tsit5", 5.0)] {
        let c = PiController::for_method(&embedded_pair(name).unwrap());
        assert_eq!(c.beta2, 0.04, "{name}");
        assert!(close(c.beta1, 1.0 / k - 0.03), "{name}: beta1 {}", c.beta1);
        assert_eq!((c.safety, c.fac_min, c.fac_max), (0.9, 0.2, 10.0), "{name}");
    }
    let dopri5 = PiController::for_method(&embedded_pair("dopri5").unwrap());
    assert!((dopri5.beta1 - 0.17).abs() < 1e-15);
    let bs3 = PiController::for_method(&embedded_pair("bs3").unwrap());
    assert!((bs3.beta1 - 0.303).abs() < 5e-4);
    // The steady accepted error: 0.9^(1 / (beta1 - beta2)) = 0.44 of the tolerance (5(4)).
    let settled = 0.9f64.powf(1.0 / (dopri5.beta1 - dopri5.beta2));
    assert!((settled - 0.44).abs() < 0.005, "{settled}");
}

#[test]
fn the_previous_error_starts_at_and_is_floored_at_1e_minus_4() {
    let (beta1, beta2) = (0.17, 0.04);
    // Fresh: err_prev = 1e-4, so err = 1 gives 0.9 * 1e-4^beta2.
    let mut c = PiController::new(beta1, beta2);
    let start = 0.9 * 1e-4f64.powf(beta2);
    assert!(close(c.accept(1.0, 1.0), start));
    // A tiny accepted error is remembered as 1e-4, not as itself.
    c.accept(1e-12, 1.0);
    assert!(close(c.accept(1.0, 1.0), start));
    // An error above the floor is remembered as it is.
    c.accept(0.5, 1.0);
    assert!(close(c.accept(1.0, 1.0), 0.9 * 0.5f64.powf(beta2)));
    // reset forgets it.
    c.reset();
    assert!(close(c.accept(1.0, 1.0), start));
}

/// A run of `name` on the unit oscillator to `t_end` at rtol = atol = `tol`: the summary and
/// the time of every accepted state (0: the start).
fn run(name: &str, tol: f64, t_end: f64) -> (AdaptiveSummary, Vec<f64>, State) {
    let (system, mut state) = oscillator(1.0, 0.0, 1.0);
    let options = AdaptiveOptions::new(Tolerances::new(tol, tol).unwrap(), t_end, None);
    let mut times = Vec::new();
    let s = simulate_adaptive(
        &system,
        &embedded_pair(name).unwrap(),
        &mut state,
        &options,
        &mut |o, s| {
            if let Observation::Step(_) = o {
                times.push(s.t);
            }
        },
    )
    .unwrap();
    (s, times, state)
}

#[test]
fn the_first_step_is_hairers_heuristic_worked_out_on_the_oscillator() {
    // y = (x, v) of both particles, 12 components; x1 = 1 (scale 2 tol), every other 0 (tol).
    // f0: dv1/dt = -1, the rest 0. d0 = 1 / (2 tol sqrt 12), d1 = 1 / (tol sqrt 12), so
    // h0 = 0.01 d0 / d1 = 0.005. The Euler stage moves v1 to -0.005: f1 - f0 = -0.005 in
    // dx1/dt (scale 2 tol), d2 = d0. h1 = (0.01 / max(d1, d2))^(1/p) = (0.01 tol sqrt 12)^(1/p)
    // with p the method's order; the first step is min(100 h0, h1).
    for (name, p) in [("bs3", 3.0), ("dopri5", 5.0), ("tsit5", 5.0)] {
        // At tol = 10, h1 > 0.5 and 100 h0 = 0.5 is the step.
        for tol in [10.0, 1e-3, 1e-6, 1e-9] {
            let (s, _, _) = run(name, tol, 10.0);
            let h1 = (0.01 * tol * 12f64.sqrt()).powf(1.0 / p);
            let want = (100.0 * 0.005f64).min(h1);
            assert!(
                (s.first_dt / want - 1.0).abs() < 1e-12,
                "{name} tol {tol}: first dt {} against {want}",
                s.first_dt
            );
        }
    }
}

#[test]
fn the_last_step_is_stretched_onto_t_end_rather_than_leaving_a_sliver() {
    for name in ["bs3", "dopri5", "tsit5"] {
        let (_, times, _) = run(name, 1e-6, 10.0);
        // Step k of the run to 10 s: h from t_{k-1} to t_k.
        let k = 12;
        let (before, at) = (times[k - 1], times[k]);
        let h = at - before;
        // t_end 0.5% of h past t_k: the step from t_{k-1} stretches onto it (k steps).
        let t_end = at + 0.005 * h;
        let (s, t, end) = run(name, 1e-6, t_end);
        assert_eq!(end.t, t_end, "{name}");
        assert_eq!(s.accepted_steps, k, "{name}: a sliver step was left");
        assert_eq!(t[k - 1], before, "{name}: the steps before changed");
        // 2% past t_k is more than the 1% allowance: a last short step of its own.
        let (s, t, end) = run(name, 1e-6, at + 0.02 * h);
        assert_eq!(end.t, at + 0.02 * h, "{name}");
        assert_eq!(s.accepted_steps, k + 1, "{name}");
        assert_eq!(t[k], at, "{name}");
    }
}

#[test]
fn bs3_frames_never_shorten_a_step() {
    let (system, state) = oscillator(1.0, 0.0, 1.0);
    let tol = Tolerances::new(1e-6, 1e-6).unwrap();
    let rk = embedded_pair("bs3").unwrap();
    let mut plain_state = state.clone();
    let plain = simulate_adaptive(
        &system,
        &rk,
        &mut plain_state,
        &AdaptiveOptions::new(tol, 10.0, None),
        &mut |_, _| {},
    )
    .unwrap();
    let options = AdaptiveOptions {
        frame_interval: Some(1.0 / 60.0),
        ..AdaptiveOptions::new(tol, 10.0, None)
    };
    let mut framed_state = state.clone();
    let mut frames = Vec::new();
    let framed = simulate_adaptive(&system, &rk, &mut framed_state, &options, &mut |o, s| {
        if let Observation::Frame(j) = o {
            frames.push((j, s.t));
        }
    })
    .unwrap();
    // Fewer steps than frames, so frames fall inside steps; the steps and the bits are the same.
    assert!(plain.accepted_steps < 601, "{}", plain.accepted_steps);
    assert_eq!(
        (framed.accepted_steps, framed.rejected_steps),
        (plain.accepted_steps, plain.rejected_steps)
    );
    assert_eq!(framed_state, plain_state);
    assert_eq!(frames.len(), 601);
    for (j, t) in frames {
        assert_eq!(t, (j as f64 * (1.0 / 60.0)).min(10.0), "frame {j}");
    }
}
