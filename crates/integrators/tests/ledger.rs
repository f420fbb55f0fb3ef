//! Energy-ledger truths: on `oscillator` the physical part is 0 and the numerical part follows
//! each method's exact per-step energy factor; on `damped-oscillator` the physical part
//! converges at the method's order to the exact damping work.
use timestep_integrators::{by_name, simulate, EnergyLedger, LedgerStep, RunOptions};
use timestep_scenes::{builtin, Scene};

/// Run `method` on `scene` with step `dt` to `t_end`, returning every ledger step and the ledger.
fn ledger_run(scene: &Scene, method: &str, dt: f64, t_end: f64) -> (Vec<LedgerStep>, EnergyLedger) {
    let integrator = by_name(method).unwrap();
    let system = &scene.system;
    let mut stepper = integrator.init(system).unwrap();
    let mut state = scene.initial.clone();
    let mut ledger = EnergyLedger::for_order(system, integrator.order());
    let mut steps = Vec::new();
    let options = RunOptions::new(dt, t_end, Some(scene.energy_scale()));
    let summary = simulate(
        system,
        stepper.as_mut(),
        &mut state,
        &options,
        &mut |_, s| {
            steps.extend(ledger.observe(system, s));
        },
    )
    .unwrap();
    assert!(!summary.diverged(), "{method} diverged at dt {dt}");
    (steps, ledger)
}

/// `|R(i w dt)|^2`, the exact factor by which one step multiplies `E = (x^2 + v^2) / 2` on
/// the unit oscillator (the step is a scaled rotation, so the factor is the same every step).
fn energy_factor(method: &str, h: f64) -> f64 {
    let h2 = h * h;
    match method {
        "forward-euler" => 1.0 + h2,
        // R = 1 + z + z^2/2: |R(ih)|^2 = (1 - h^2/2)^2 + h^2.
        "heun" | "midpoint" => 1.0 + h2 * h2 / 4.0,
        // R = 1 + z + z^2/2 + z^3/6 + z^4/24.
        "rk4" => (1.0 - h2 / 2.0 + h2 * h2 / 24.0).powi(2) + (h - h * h2 / 6.0).powi(2),
        "backward-euler" | "linearized-backward-euler" => 1.0 / (1.0 + h2),
        // R = (1 + z/2) / (1 - z/2) has modulus 1 on the imaginary axis.
        "implicit-midpoint" => 1.0,
        other => panic!("no constant energy factor for {other}"),
    }
}

#[test]
fn oscillator_numerical_part_follows_each_methods_energy_factor() {
    let scene = builtin("oscillator").unwrap();
    let dt = 0.125;
    for method in [
        "forward-euler",
        "heun",
        "midpoint",
        "rk4",
        "backward-euler",
        "linearized-backward-euler",
        "implicit-midpoint",
    ] {
        let (steps, ledger) = ledger_run(&scene, method, dt, scene.t_end);
        assert_eq!(steps.len(), 80);
        let factor = energy_factor(method, dt);
        let mut energy = 0.5;
        for (n, step) in steps.iter().enumerate() {
            assert_eq!(step.physical_work, 0.0, "{method}: no damping, no work");
            let expected = (factor - 1.0) * energy;
            assert!(
                (step.numerical_change - expected).abs() <= 1e-9 * energy,
                "{method} step {}: numerical {} expected {expected}",
                n + 1,
                step.numerical_change
            );
            energy *= factor;
        }
        assert_eq!(ledger.physical_loss(), 0.0);
        let total = 0.5 * (factor.powi(80) - 1.0);
        assert!(
            (ledger.numerical_change() - total).abs() <= 1e-9 * (0.5 + total.abs()),
            "{method}: total numerical {} expected {total}",
            ledger.numerical_change()
        );
    }
}

#[test]
fn oscillator_numerical_part_of_symplectic_methods_and_bdf2_stays_bounded() {
    let scene = builtin("oscillator").unwrap();
    let dt = 0.125;
    let t_end = 200.0; // 1600 steps, about 32 periods
    for method in ["symplectic-euler", "velocity-verlet", "bdf2"] {
        let (steps, ledger) = ledger_run(&scene, method, dt, t_end);
        assert_eq!(ledger.physical_loss(), 0.0);
        let mut cumulative = 0.0f64;
        let (mut first_half, mut second_half) = (0.0f64, 0.0f64);
        for (n, step) in steps.iter().enumerate() {
            cumulative += step.numerical_change;
            if n < steps.len() / 2 {
                first_half = first_half.max(cumulative.abs());
            } else {
                second_half = second_half.max(cumulative.abs());
            }
        }
        if method == "bdf2" {
            // BDF2 damps the oscillator (|R| < 1 on the imaginary axis): the numerical part
            // only removes energy, and never more than there was.
            assert!(
                steps.iter().all(|s| s.numerical_change <= 1e-12),
                "bdf2 injected energy"
            );
            assert!(cumulative < 0.0 && cumulative > -0.5, "bdf2: {cumulative}");
        } else {
            // A bounded oscillation (|E - E0| <= (dt/2) E0 / (1 - dt/2), see energy.rs), not
            // a drift: the second half swings no wider than the first.
            let bound = (0.5 * dt / 2.0) / (1.0 - dt / 2.0);
            assert!(first_half <= bound, "{method}: {first_half} > {bound}");
            assert!(
                second_half <= first_half * (1.0 + 1e-3),
                "{method}: drift {first_half} -> {second_half}"
            );
        }
    }
}

/// The exact damping work `int_0^T c v^2 dt` on `damped-oscillator`, `v(t) = -e^(-a t) sin(w t) / w`
/// with `a = c / 2 = 1/20`, `w^2 = 1 - a^2`: `c / (2 w^2) [int e^(-2at) - int e^(-2at) cos(2wt)]`.
fn exact_damping_work(t: f64) -> f64 {
    let (c, a) = (0.1, 0.05);
    let w = (1.0f64 - a * a).sqrt();
    let b = 2.0 * a;
    let om = 2.0 * w;
    let plain = (1.0 - (-b * t).exp()) / b;
    // int_0^T e^(-bt) cos(om t) dt = [e^(-bt) (om sin(om t) - b cos(om t))]_0^T / (b^2 + om^2).
    let cosine =
        ((-b * t).exp() * (om * (om * t).sin() - b * (om * t).cos()) + b) / (b * b + om * om);
    c / (2.0 * w * w) * (plain - cosine)
}

#[test]
fn exact_damping_work_matches_the_energy_balance_of_the_exact_solution() {
    // E(0) - E(T) = damping work, with E = (x^2 + v^2) / 2 on the exact solution of scenes.md.
    let (a, t) = (0.05f64, 10.0f64);
    let w = (1.0 - a * a).sqrt();
    let x = (-a * t).exp() * ((w * t).cos() + (w * t).sin() / (20.0 * w));
    let v = -(-a * t).exp() * (w * t).sin() / w;
    let balance = 0.5 - 0.5 * (x * x + v * v);
    assert!((exact_damping_work(t) - balance).abs() < 1e-14, "{balance}");
}

#[test]
fn damped_oscillator_physical_part_converges_at_the_methods_order() {
    let scene = builtin("damped-oscillator").unwrap();
    let exact = exact_damping_work(scene.t_end);
    let methods = [
        ("forward-euler", 1, 4..=8),
        ("symplectic-euler", 1, 4..=8),
        ("backward-euler", 1, 4..=8),
        ("linearized-backward-euler", 1, 4..=8),
        ("heun", 2, 4..=8),
        ("midpoint", 2, 4..=8),
        ("velocity-verlet", 2, 4..=8),
        ("implicit-midpoint", 2, 4..=8),
        ("bdf2", 2, 4..=8),
        ("rk4", 4, 4..=7),
    ];
    let mut failures = Vec::new();
    for (method, order, exponents) in methods {
        let errors: Vec<f64> = exponents
            .clone()
            .map(|p| {
                let dt = 0.5f64.powi(p);
                let (_, ledger) = ledger_run(&scene, method, dt, scene.t_end);
                (ledger.physical_loss() - exact).abs()
            })
            .collect();
        let rates: Vec<f64> = errors.windows(2).map(|e| (e[0] / e[1]).log2()).collect();
        let observed = rates.iter().sum::<f64>() / rates.len() as f64;
        if (observed - order as f64).abs() >= 0.2 {
            failures.push(format!(
                "{method}: observed order {observed:.3} (errors {errors:?}), claimed {order}"
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
