use timestep_scenes::{builtin, KnownAnswer};

/// Central first and second differences of `f` at `t` with step `h`.
fn derivatives(f: impl Fn(f64) -> f64, t: f64, h: f64) -> (f64, f64) {
    let (a, b, c) = (f(t - h), f(t), f(t + h));
    ((c - a) / (2.0 * h), (c - 2.0 * b + a) / (h * h))
}

fn x1(answer: KnownAnswer) -> impl Fn(f64) -> f64 {
    move |t| answer.positions(t)[3]
}

#[test]
fn answers_at_t0_equal_the_initial_states() {
    for name in ["oscillator", "damped-oscillator"] {
        let s = builtin(name).unwrap();
        let a = s.known_answer.unwrap();
        assert_eq!(a.positions(0.0), s.initial.x, "{name}");
        assert_eq!(a.velocities(0.0), s.initial.v, "{name}");
        assert_eq!(a.state(0.0), s.initial, "{name}");
        assert_eq!(a.scene_name(), name);
    }
}

#[test]
fn oscillator_answer_is_cos_and_minus_sin() {
    let a = KnownAnswer::Oscillator;
    for t in [0.0, 0.5, 1.0, 3.0, 10.0] {
        assert_eq!(a.positions(t), [0.0, 0.0, 0.0, t.cos(), 0.0, 0.0]);
        assert_eq!(a.velocities(t), [0.0, 0.0, 0.0, -t.sin(), 0.0, 0.0]);
    }
}

#[test]
fn damped_answer_starts_at_one_at_rest() {
    let a = KnownAnswer::DampedOscillator;
    assert_eq!(a.positions(0.0)[3], 1.0);
    assert_eq!(a.velocities(0.0)[3], 0.0);
    // x'(0) = 0 by the formula itself, not only by velocities().
    let (d1, _) = derivatives(x1(a), 0.0, 1e-5);
    assert!(d1.abs() < 1e-8, "x'(0) = {d1}");
}

#[test]
fn damped_answer_solves_the_ode_by_finite_differences() {
    let a = KnownAnswer::DampedOscillator;
    let h = 1e-3;
    for t in [0.3, 1.0, 2.5, 5.0, 7.7, 10.0] {
        let (d1, d2) = derivatives(x1(a), t, h);
        let x = x1(a)(t);
        let residual = d2 + 0.1 * d1 + x;
        assert!(
            residual.abs() < 1e-6,
            "t = {t}: x'' + 0.1 x' + x = {residual}"
        );
        let v = a.velocities(t)[3];
        assert!((v - d1).abs() < 1e-6, "t = {t}: v = {v}, dx/dt = {d1}");
    }
}

#[test]
fn damped_answer_decays_as_e_to_the_minus_t_over_20() {
    // x'' + 0.1 x' + x = 0: zeta = 0.05, x = e^(-t/20) (cos w_d t + sin(w_d t) / (20 w_d)),
    // w_d = sqrt(1 - 1/400). At whole periods t_k = 2 pi k / w_d the sine vanishes and the
    // cosine is 1, so x(t_k) = e^(-t_k/20) exactly; at half periods x = -e^(-t/20).
    let a = KnownAnswer::DampedOscillator;
    let w_d = (1.0 - 1.0 / 400.0f64).sqrt();
    for k in 0..8 {
        let t = std::f64::consts::PI * k as f64 / w_d;
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        let envelope = sign * (-t / 20.0).exp();
        let x = x1(a)(t);
        // Round-off of cos/sin at t up to 25 s: a few ulps of t.
        assert!(
            (x - envelope).abs() <= 1e-14,
            "t = {t}: x = {x}, e^(-t/20) = {envelope}"
        );
    }
}

#[test]
fn answers_agree_with_the_scene_forces() {
    // x'' from the answer equals M^-1 F of the scene at the answer's state.
    for name in ["oscillator", "damped-oscillator"] {
        let s = builtin(name).unwrap();
        let a = s.known_answer.unwrap();
        for t in [0.7, 4.0, 9.0] {
            let (_, d2) = derivatives(x1(a), t, 1e-3);
            let mut acc = vec![0.0; 6];
            s.system
                .accelerations_at(&a.positions(t), &a.velocities(t), t, &mut acc);
            assert!(
                (acc[3] - d2).abs() < 1e-6,
                "{name} at t = {t}: {} vs {d2}",
                acc[3]
            );
            assert_eq!(&acc[..3], [0.0; 3]);
        }
    }
}

#[test]
fn oscillator_answer_keeps_energy_one_half() {
    let s = builtin("oscillator").unwrap();
    let a = s.known_answer.unwrap();
    for t in [0.0, 1.3, 6.0, 10.0] {
        let e = s.system.total_energy(&a.state(t));
        assert!((e - 0.5).abs() < 1e-14, "E({t}) = {e}");
    }
}
