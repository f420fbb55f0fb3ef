//! The stable dt of a scene, predicted from its fastest mode and measured by bisection (issue 4).
use timestep_integrators::{by_name, registry, Integrator};
use timestep_scenes::{builtin, Scene};
use timestep_stability::{
    analyse, check_run, horizon, method_dt_limit, predicted_dt, Limit, MeasureOptions,
    MethodDtLimit,
};

fn limit(scene: &Scene, method: &dyn Integrator) -> MethodDtLimit {
    let analysis = analyse(scene).unwrap();
    method_dt_limit(
        scene,
        &analysis,
        method,
        &MeasureOptions::default(),
        &|_, _| {},
    )
    .unwrap()
}

fn assert_agree(scene: &Scene, method: &str, tol: f64) -> MethodDtLimit {
    let r = limit(scene, by_name(method).unwrap().as_ref());
    match (r.dt_predicted, r.dt_measured) {
        (Limit::Finite(p), Limit::Finite(m)) if p > 0.0 => {
            assert!(
                (m / p - 1.0).abs() < tol,
                "{method} on {}: predicted {p}, measured {m}",
                scene.name
            );
        }
        (p, m) => assert_eq!(p, m, "{method} on {}", scene.name),
    }
    r
}

#[test]
fn predicted_equals_measured_on_the_oscillators() {
    for name in ["oscillator", "damped-oscillator"] {
        let scene = builtin(name).unwrap();
        for m in registry() {
            let r = assert_agree(&scene, m.info().name, 0.01);
            if name == "oscillator" && ["forward-euler", "heun", "midpoint"].contains(&r.method) {
                assert_eq!(r.dt_predicted, Limit::Finite(0.0), "{}", r.method);
            }
        }
    }
}

#[test]
fn predicted_equals_measured_within_10_percent_on_chain_and_cloth() {
    for name in ["chain-16", "cloth-16"] {
        let scene = builtin(name).unwrap();
        for method in ["symplectic-euler", "velocity-verlet", "rk4"] {
            assert_agree(&scene, method, 0.10);
        }
    }
}

#[test]
fn backward_euler_is_measured_unconditionally_stable() {
    let be = by_name("backward-euler").unwrap();
    for name in ["pendulum", "chain-16", "cloth-16"] {
        let scene = builtin(name).unwrap();
        let r = limit(&scene, be.as_ref());
        assert_eq!(r.dt_predicted, Limit::Infinite, "{name}");
        assert_eq!(r.dt_measured, Limit::Infinite, "{name}");
    }
}

#[test]
fn linearized_backward_euler_and_implicit_midpoint_fail_on_stiff_nonlinear_springs() {
    let options = MeasureOptions::default();
    let rise = options.bounded_rise;
    let pendulum = builtin("pendulum").unwrap();
    let h = horizon(&pendulum, 100.0, &options);
    for method in ["linearized-backward-euler", "implicit-midpoint"] {
        let m = by_name(method).unwrap();
        let c = check_run(&pendulum, m.as_ref(), 0.5, h, rise, &options).unwrap();
        assert!(!c.stable(), "{method} on pendulum at dt 0.5: {c:?}");
    }
    let be = by_name("backward-euler").unwrap();
    assert!(check_run(&pendulum, be.as_ref(), 0.5, h, rise, &options)
        .unwrap()
        .stable());
    // Cloth: linearized backward Euler blows up at dt = 0.1, so its limit is finite.
    let cloth = builtin("cloth-16").unwrap();
    let r = limit(
        &cloth,
        by_name("linearized-backward-euler").unwrap().as_ref(),
    );
    assert_eq!(r.dt_predicted, Limit::Infinite);
    let measured = r.dt_measured.value().expect("finite measured limit");
    assert!(measured > 0.0 && measured < 0.1, "measured {measured}");
}

#[test]
fn a_stiff_spring_is_named_and_sets_the_step() {
    let mut scene = builtin("cloth-16").unwrap();
    let n = 16;
    let (a, b) = (7 + n * 7, 8 + n * 7); // an interior structural spring along x
    let idx = scene
        .springs
        .iter()
        .position(|s| (s.i, s.j) == (a, b) || (s.i, s.j) == (b, a))
        .expect("structural spring");
    let plain = analyse(&scene).unwrap();
    scene.springs[idx].k = 5e5;
    scene.system = scene.build_system().unwrap();
    let stiff = analyse(&scene).unwrap();
    assert_eq!(stiff.limiting_springs(3)[0], idx, "{:?}", stiff.springs);
    let mut particles = stiff.limiting_particles(2);
    particles.sort();
    assert_eq!(particles, vec![a, b]);
    let se = by_name("symplectic-euler").unwrap();
    let dt = predicted_dt(se.as_ref(), stiff.omega_max, stiff.zeta)
        .unwrap()
        .value()
        .unwrap();
    let m: f64 = 1.0 / 256.0;
    let own = 2.0 / (2.0 * 5e5_f64 / m).sqrt();
    assert!((dt / own - 1.0).abs() < 0.10, "dt {dt} vs {own}");
    let before = predicted_dt(se.as_ref(), plain.omega_max, plain.zeta)
        .unwrap()
        .value()
        .unwrap();
    assert!(before / dt > 3.0, "unmodified {before} vs stiff {dt}");
}

#[test]
fn the_fastest_mode_of_simple_scenes_is_exact() {
    let osc = analyse(&builtin("damped-oscillator").unwrap()).unwrap();
    assert!((osc.omega_max - 1.0).abs() < 1e-12);
    assert!((osc.zeta - 0.05).abs() < 1e-12);
    let pendulum = analyse(&builtin("pendulum").unwrap()).unwrap();
    assert!((pendulum.omega_max - 100.0).abs() < 1e-9);
    // Gershgorin bounds the spectral figure from above.
    let cloth = analyse(&builtin("cloth-16").unwrap()).unwrap();
    assert!(cloth.gershgorin_omega >= cloth.omega_max);
    assert!(cloth.stiffness_mode.residual <= 1e-6 * cloth.omega_max.powi(2));
}
