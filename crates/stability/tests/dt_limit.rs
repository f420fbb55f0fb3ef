//! The stable dt of a scene, predicted from its fastest mode and measured by bisection
//! (issue 4), each checked against an independent value (issue 11): closed forms and
//! hand-written amplification matrices on the damped oscillator, a dense eigen-solve of the
//! linearized chain and cloth.
use nalgebra::{DMatrix, SymmetricEigen};
use num_complex::Complex64;
use timestep_integrators::{by_name, registry, Integrator};
use timestep_model::{DenseJacobian, Wrt};
use timestep_scenes::{builtin, Scene};
use timestep_stability::{
    analyse, check_run, horizon, measure_limit_up_to, method_dt_limit, oscillator_limit,
    predicted_dt, smallest_limit, Limit, LimitQuestion, MeasureOptions, MethodDtLimit,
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
fn predicted_equals_measured_to_a_tenth_of_a_percent_on_the_oscillators() {
    for name in ["oscillator", "damped-oscillator"] {
        let scene = builtin(name).unwrap();
        for m in registry() {
            let r = assert_agree(&scene, m.info().name, 1e-3);
            if name == "oscillator" && ["forward-euler", "heun", "midpoint"].contains(&r.method) {
                assert_eq!(r.dt_predicted, Limit::Finite(0.0), "{}", r.method);
            }
        }
    }
}

/// The first `s > 0` where `radius(s) > 1 + 1e-12`: a fine geometric scan (0.1% steps from
/// 1e-3) and bisection to 1e-15; `None` when stable up to 1e4.
fn first_crossing(radius: impl Fn(f64) -> f64) -> Option<f64> {
    let unstable = |s: f64| radius(s) > 1.0 + 1e-12;
    let mut lo = 1e-3;
    assert!(!unstable(lo), "unstable at the smallest step");
    while lo < 1e4 {
        let hi = lo * 1.001;
        if unstable(hi) {
            let (mut a, mut b) = (lo, hi);
            while b - a > 1e-15 * b {
                let m = 0.5 * (a + b);
                if unstable(m) {
                    b = m;
                } else {
                    a = m;
                }
            }
            return Some(0.5 * (a + b));
        }
        lo = hi;
    }
    None
}

/// `|R(z)|` on the ray `z = s (-zeta + i sqrt(1 - zeta^2))` of the damped oscillator.
fn on_ray(r: impl Fn(Complex64) -> Complex64, zeta: f64) -> impl Fn(f64) -> f64 {
    move |s| r(Complex64::new(-zeta * s, s * (1.0 - zeta * zeta).sqrt())).norm()
}

/// Spectral radius of the real 2x2 matrix with columns `c0`, `c1` (trace/determinant roots).
fn radius_2x2(c0: (f64, f64), c1: (f64, f64)) -> f64 {
    let (tr, det) = (c0.0 + c1.1, c0.0 * c1.1 - c1.0 * c0.1);
    let disc = tr * tr - 4.0 * det;
    if disc < 0.0 {
        det.sqrt()
    } else {
        (tr.abs() + disc.sqrt()) / 2.0
    }
}

/// Velocity Verlet with the predicted closing velocity on `x'' = -k x - c x'`, dt = 1, as
/// `docs/methods.md` writes it (not the crate's code).
fn velocity_verlet_map(k: f64, c: f64, (x, v): (f64, f64)) -> (f64, f64) {
    let a0 = -k * x - c * v;
    let v_half = v + 0.5 * a0;
    let x1 = x + v_half;
    let v_pred = v + a0;
    (x1, v_half + 0.5 * (-k * x1 - c * v_pred))
}

/// XPBD on `x'' = -k x - c x'` (drag, unit mass), dt = 1, one pass, as `docs/methods.md`
/// writes it: `v1 = v - c v`, `x~ = x + v1`, `x' = x~ / (1 + k)` (the constraint solved with
/// compliance `1/k`), `v' = x' - x`.
fn xpbd_map(k: f64, c: f64, (x, v): (f64, f64)) -> (f64, f64) {
    let x1 = (x + (1.0 - c) * v) / (1.0 + k);
    (x1, x1 - x)
}

/// Independent stability limits in `w dt` on the damped oscillator with damping ratio `zeta`.
fn theory_limit(method: &str, zeta: f64) -> Limit {
    let heun = |z: Complex64| 1.0 + z + z * z / 2.0;
    let rk4 = |z: Complex64| 1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0;
    let finite = |s: Option<f64>| Limit::Finite(s.expect("a finite limit"));
    match method {
        // |1 + z|^2 = 1 - 2 zeta s + s^2 <= 1.
        "forward-euler" => Limit::Finite(2.0 * zeta),
        // Amplification [[1 - s^2, s (1 - 2 zeta s)]; ...]: trace 2 - s^2 - 2 zeta s, det
        // 1 - 2 zeta s; the real root leaves the unit circle at -1 when s^2 + 2 zeta s = 4.
        "symplectic-euler" => Limit::Finite(2.0 * ((1.0 + zeta * zeta).sqrt() - zeta)),
        "heun" | "midpoint" => finite(first_crossing(on_ray(heun, zeta))),
        "rk4" => finite(first_crossing(on_ray(rk4, zeta))),
        "velocity-verlet" => finite(first_crossing(|s| {
            let (k, c) = (s * s, 2.0 * zeta * s);
            radius_2x2(
                velocity_verlet_map(k, c, (1.0, 0.0)),
                velocity_verlet_map(k, c, (0.0, 1.0)),
            )
        })),
        // A-stable: |R| <= 1 on the whole closed left half-plane. Projective dynamics is
        // backward Euler exactly on a linear spring and drag.
        "backward-euler"
        | "linearized-backward-euler"
        | "implicit-midpoint"
        | "bdf2"
        | "projective-dynamics" => Limit::Infinite,
        "xpbd" => first_crossing(|s| {
            let (k, c) = (s * s, 2.0 * zeta * s);
            radius_2x2(xpbd_map(k, c, (1.0, 0.0)), xpbd_map(k, c, (0.0, 1.0)))
        })
        .map_or(Limit::Infinite, Limit::Finite),
        other => panic!("no theory for {other}"),
    }
}

#[test]
fn oscillator_limits_match_closed_forms_and_amplification_matrices() {
    // Issue 11's figure: 1.9025 at zeta = 0.05 for symplectic Euler, probed through its step.
    let se = by_name("symplectic-euler").unwrap();
    let probed = oscillator_limit(se.as_ref(), 0.05).unwrap();
    assert!(
        matches!(probed, Limit::Finite(p) if (p - 1.9025).abs() < 5e-5),
        "{probed:?}"
    );
    for zeta in [0.0, 0.05, 0.178, 0.5] {
        for m in registry() {
            let name = m.info().name;
            if zeta == 0.0 && ["forward-euler", "heun", "midpoint"].contains(&name) {
                // Unstable at every w dt > 0 on an undamped mode.
                assert_eq!(
                    oscillator_limit(m.as_ref(), 0.0).unwrap(),
                    Limit::Finite(0.0)
                );
                continue;
            }
            let probed = oscillator_limit(m.as_ref(), zeta).unwrap();
            match (theory_limit(name, zeta), probed) {
                (Limit::Finite(t), Limit::Finite(p)) => assert!(
                    (p / t - 1.0).abs() < 1e-9,
                    "{name} at zeta {zeta}: probed {p}, theory {t}"
                ),
                (t, p) => assert_eq!(t, p, "{name} at zeta {zeta}"),
            }
        }
    }
}

#[test]
fn the_damped_oscillator_scene_is_predicted_from_theory_and_measured_within_a_tenth_of_a_percent() {
    let scene = builtin("damped-oscillator").unwrap();
    for m in registry() {
        let name = m.info().name;
        let r = assert_agree(&scene, name, 1e-3);
        // w = 1 rad/s, zeta = 0.05: the predicted dt is the theory's w dt.
        match (theory_limit(name, 0.05), r.dt_predicted) {
            (Limit::Finite(t), Limit::Finite(p)) => {
                assert!((p / t - 1.0).abs() < 1e-9, "{name}: {p} vs {t}")
            }
            (t, p) => assert_eq!(t, p, "{name}"),
        }
    }
}

#[test]
fn the_pendulum_prediction_is_its_axial_mode_through_the_undamped_limits() {
    // w = sqrt(k / m) = 100 rad/s and no damping: dt = (w dt limit) / 100.
    let scene = builtin("pendulum").unwrap();
    let analysis = analyse(&scene).unwrap();
    assert!((analysis.omega_max - 100.0).abs() < 1e-9);
    assert_eq!(analysis.zeta, 0.0);
    for (method, expected) in [
        ("forward-euler", Limit::Finite(0.0)),
        ("heun", Limit::Finite(0.0)),
        ("midpoint", Limit::Finite(0.0)),
        ("symplectic-euler", Limit::Finite(2e-2)),
        ("velocity-verlet", Limit::Finite(2e-2)),
        ("rk4", Limit::Finite(8f64.sqrt() / 100.0)),
        ("backward-euler", Limit::Infinite),
        ("linearized-backward-euler", Limit::Infinite),
        ("implicit-midpoint", Limit::Infinite),
        ("bdf2", Limit::Infinite),
    ] {
        let m = by_name(method).unwrap();
        let p = predicted_dt(m.as_ref(), analysis.omega_max, analysis.zeta).unwrap();
        match (expected, p) {
            (Limit::Finite(e), Limit::Finite(p)) if e > 0.0 => {
                assert!(
                    (p / e - 1.0).abs() < 1e-9,
                    "{method}: predicted {p}, theory {e}"
                )
            }
            (e, p) => assert_eq!(e, p, "{method}"),
        }
    }
    // The symplectic methods' measured limits sit on the prediction: the axial mode is
    // the one that goes unstable (measured 1.997e-2 for both).
    for method in ["symplectic-euler", "velocity-verlet"] {
        assert_agree(&scene, method, 5e-3);
    }
}

/// `w_max` and the Rayleigh damping ratio of the fastest mode from a dense eigen-solve of
/// `M^-1/2 K M^-1/2` (`K = -dF/dx`, symmetric part, free unknowns), with the gap to the next
/// eigenvalue (relative).
fn dense_fastest_mode(scene: &Scene) -> (f64, f64, f64) {
    let particles = scene.system.particles();
    let n = particles.len();
    let mut jac = DenseJacobian::zeros(n);
    let s = &scene.initial;
    scene.system.jacobian_at(&s.x, &s.v, s.t, &mut jac);
    let free: Vec<usize> = (0..3 * n)
        .filter(|&r| !particles.is_pinned(r / 3))
        .collect();
    let scale: Vec<f64> = free
        .iter()
        .map(|&r| 1.0 / particles.masses()[r / 3].sqrt())
        .collect();
    let normalized = |wrt: Wrt| {
        DMatrix::from_fn(free.len(), free.len(), |a, b| {
            let sym = -0.5 * (jac.get(wrt, free[a], free[b]) + jac.get(wrt, free[b], free[a]));
            scale[a] * sym * scale[b]
        })
    };
    let (k, c) = (normalized(Wrt::Position), normalized(Wrt::Velocity));
    let eigen = SymmetricEigen::new(k);
    let mut order: Vec<usize> = (0..free.len()).collect();
    order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
    let (top, next) = (eigen.eigenvalues[order[0]], eigen.eigenvalues[order[1]]);
    let u = eigen.eigenvectors.column(order[0]);
    let w = top.sqrt();
    let zeta = (u.transpose() * &c * u)[(0, 0)] / (2.0 * w * u.norm_squared());
    (w, zeta, (top - next) / top)
}

#[test]
fn chain_and_cloth_fastest_modes_match_a_dense_eigen_solve() {
    for name in ["chain-16", "cloth-16"] {
        let scene = builtin(name).unwrap();
        let analysis = analyse(&scene).unwrap();
        let (w, zeta, gap) = dense_fastest_mode(&scene);
        // Lanczos stops at a residual below 1e-10 w^2, which bounds the eigenvalue error.
        assert!(
            (analysis.omega_max.powi(2) / (w * w) - 1.0).abs() < 1e-10,
            "{name}: Lanczos w {} vs dense {w}",
            analysis.omega_max
        );
        // The eigenvector error is residual / gap, so zeta agrees to about 1e-10 / gap.
        assert!(gap > 1e-4, "{name}: degenerate fastest mode (gap {gap})");
        assert!(
            (analysis.zeta - zeta).abs() < 1e-8 / gap,
            "{name}: zeta {} vs dense {zeta} (gap {gap})",
            analysis.zeta
        );
        // The symplectic-Euler prediction is the closed form at the dense mode.
        let se = by_name("symplectic-euler").unwrap();
        let p = predicted_dt(se.as_ref(), analysis.omega_max, analysis.zeta)
            .unwrap()
            .value()
            .unwrap();
        let theory = 2.0 * ((1.0 + zeta * zeta).sqrt() - zeta) / w;
        assert!((p / theory - 1.0).abs() < 1e-8, "{name}: {p} vs {theory}");
    }
}

#[test]
fn predicted_equals_measured_within_one_and_a_half_percent_on_chain_and_cloth() {
    for name in ["chain-16", "cloth-16"] {
        let scene = builtin(name).unwrap();
        for method in ["symplectic-euler", "velocity-verlet", "rk4"] {
            assert_agree(&scene, method, 0.015);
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

#[test]
fn no_measured_limit_is_below_the_smallest_the_search_can_report() {
    // `smallest_limit` is what work bounds start from before any run: every non-zero
    // measured limit must be at least it (symplectic Euler is measured at 0.6 x its
    // prediction on chain-4, so the prediction would not do).
    let scene = builtin("chain-4").unwrap();
    let analysis = analyse(&scene).unwrap();
    let options = MeasureOptions::default();
    for method in registry() {
        let name = method.info().name;
        let r = limit(&scene, method.as_ref());
        let floor = smallest_limit(&scene, r.dt_predicted, analysis.omega_max, &options);
        assert!(floor > 0.0 && floor.is_finite(), "{name}: floor {floor}");
        if let Limit::Finite(m) = r.dt_measured {
            assert!(
                m == 0.0 || m >= floor,
                "{name}: measured {m} s below {floor} s"
            );
        }
    }
}

#[test]
fn a_limit_asked_up_to_a_ceiling_stops_there_and_at_the_bracket_asked_for() {
    // Symplectic Euler on the undamped oscillator (w = 1): stable exactly for dt < 2 s.
    let scene = builtin("oscillator").unwrap();
    let se = by_name("symplectic-euler").unwrap();
    let options = MeasureOptions::default();
    let predicted = predicted_dt(se.as_ref(), 1.0, 0.0).unwrap();
    let ask = |ceiling: f64, enough: &dyn Fn(f64, f64) -> bool| {
        let question = LimitQuestion { ceiling, enough };
        measure_limit_up_to(
            &scene,
            se.as_ref(),
            predicted,
            1.0,
            &question,
            &options,
            &|_, _| {},
        )
        .unwrap()
    };
    // Below the limit: stable at the ceiling, one run, "inf up to there".
    let low = ask(1.5, &|_, _| false);
    assert_eq!(
        (low.limit, low.stable_dt, low.runs),
        (Limit::Infinite, Some(1.5), 1)
    );
    // Above it, a 10% bracket: it holds the limit, and takes fewer runs than the full search.
    let coarse = ask(10.0, &|lo, hi| hi / lo < 1.1);
    let (lo, hi) = (
        coarse.stable_dt.unwrap(),
        coarse.unstable.as_ref().unwrap().0,
    );
    assert!(lo < 2.0 && 2.0 <= hi && hi / lo < 1.1, "{coarse:?}");
    let full = ask(f64::INFINITY, &|_, _| false);
    assert!(coarse.runs < full.runs, "{} vs {}", coarse.runs, full.runs);
    let dt_limit = limit(&scene, se.as_ref()).measured;
    assert_eq!(
        full, dt_limit,
        "no ceiling, nothing asked: the search of dt-limit"
    );
}
