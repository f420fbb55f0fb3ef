//! Stability regions and intercepts probed through each method's own step (issue 4).
use num_complex::Complex64;
use timestep_integrators::{by_name, ExplicitRk};
use timestep_stability::{
    amplification, analytic_r, contour, first_order_method, intercepts, oscillator_radius,
    probed_r, Limit, RegionGrid,
};

fn finite(l: Limit) -> f64 {
    l.value()
        .unwrap_or_else(|| panic!("expected a finite limit, got {l:?}"))
}

#[test]
fn real_axis_limits() {
    for (method, expected) in [
        ("forward-euler", -2.0),
        ("heun", -2.0),
        ("midpoint", -2.0),
        ("rk4", -2.785293563),
    ] {
        let i = intercepts(by_name(method).unwrap().as_ref()).unwrap();
        let got = finite(i.real_limit);
        assert!(
            (got - expected).abs() < 1e-6,
            "{method}: {got} vs {expected}"
        );
    }
}

#[test]
fn imaginary_axis_limits() {
    let rk4 = intercepts(by_name("rk4").unwrap().as_ref()).unwrap();
    assert!((finite(rk4.imag_limit) - 8f64.sqrt()).abs() < 1e-6);
    assert!((finite(rk4.oscillator_wdt_limit) - 8f64.sqrt()).abs() < 1e-6);
    for method in ["forward-euler", "heun", "midpoint"] {
        let i = intercepts(by_name(method).unwrap().as_ref()).unwrap();
        assert_eq!(i.imag_limit, Limit::Finite(0.0), "{method}");
        assert_eq!(i.oscillator_wdt_limit, Limit::Finite(0.0), "{method}");
    }
}

#[test]
fn heun_grows_by_sqrt_one_plus_wdt4_over_4_on_the_undamped_oscillator() {
    let heun = by_name("heun").unwrap();
    let rk = first_order_method("heun").unwrap();
    for s in [1e-2f64, 0.1, 0.5, 1.0, 2.0, 3.0] {
        let expected = (1.0 + s.powi(4) / 4.0).sqrt();
        let osc = oscillator_radius(heun.as_ref(), s, 0.0).unwrap();
        let scalar = probed_r(&rk, Complex64::new(0.0, s)).norm();
        assert!((osc - expected).abs() < 1e-12 * expected, "s {s}: {osc}");
        assert!(
            (scalar - expected).abs() < 1e-12 * expected,
            "s {s}: {scalar}"
        );
        assert!(osc > 1.0, "Heun must grow at every w dt > 0");
    }
}

#[test]
fn symplectic_methods_are_stable_exactly_below_wdt_2() {
    for method in ["symplectic-euler", "velocity-verlet"] {
        let m = by_name(method).unwrap();
        let i = intercepts(m.as_ref()).unwrap();
        assert!(
            (finite(i.oscillator_wdt_limit) - 2.0).abs() < 1e-6,
            "{method}"
        );
        assert_eq!(i.real_limit, Limit::NotApplicable);
        assert_eq!(i.imag_limit, Limit::NotApplicable);
        assert!(amplification(m.as_ref(), 2.0 - 1e-6, 0.0)
            .unwrap()
            .is_stable());
        assert!(!amplification(m.as_ref(), 2.0 + 1e-6, 0.0)
            .unwrap()
            .is_stable());
    }
}

#[test]
fn implicit_methods_are_stable_on_the_sampled_left_half_plane() {
    for method in [
        "backward-euler",
        "linearized-backward-euler",
        "implicit-midpoint",
        "bdf2",
    ] {
        let m = by_name(method).unwrap();
        let i = intercepts(m.as_ref()).unwrap();
        assert_eq!(i.real_limit, Limit::Infinite, "{method}");
        assert_eq!(i.imag_limit, Limit::Infinite, "{method}");
        assert_eq!(i.oscillator_wdt_limit, Limit::Infinite, "{method}");
        // z = s (-zeta +- i sqrt(1 - zeta^2)) covers the closed left half-plane.
        for e in -3..=4 {
            for mant in [1.0, 2.2, 4.7] {
                let s = mant * 10f64.powi(e);
                for k in 0..=10 {
                    let zeta = k as f64 / 10.0;
                    let r = oscillator_radius(m.as_ref(), s, zeta).unwrap();
                    assert!(r <= 1.0 + 1e-12, "{method} at w dt {s}, zeta {zeta}: {r}");
                }
            }
        }
    }
}

#[test]
fn probed_and_analytic_stability_functions_agree() {
    for rk in [
        ExplicitRk::forward_euler(),
        ExplicitRk::heun(),
        ExplicitRk::midpoint(),
        ExplicitRk::rk4(),
    ] {
        for a in 0..=40 {
            for b in 0..=40 {
                let z = Complex64::new(-4.0 + 5.0 * a as f64 / 40.0, -4.0 + 8.0 * b as f64 / 40.0);
                let (p, q) = (probed_r(&rk, z), analytic_r(&rk.tableau, z));
                assert!(
                    (p - q).norm() <= 1e-12 * q.norm().max(1.0),
                    "{} at {z}: {p} vs {q}",
                    rk.tableau.name
                );
            }
        }
    }
}

#[test]
fn runge_kutta_on_the_oscillator_matches_the_scalar_probe() {
    // The particle stepper on the oscillator is the tableau on y = (x, v): eigenvalues R(+-i w dt).
    for name in ["forward-euler", "heun", "midpoint", "rk4"] {
        let m = by_name(name).unwrap();
        let rk = first_order_method(name).unwrap();
        for s in [0.3, 1.0, 2.5] {
            for zeta in [0.0, 0.4] {
                let z = Complex64::new(-zeta * s, s * (1.0 - zeta * zeta).sqrt());
                let scalar = probed_r(&rk, z).norm();
                let osc = oscillator_radius(m.as_ref(), s, zeta).unwrap();
                assert!(
                    (scalar - osc).abs() < 1e-12 * scalar.max(1.0),
                    "{name} {s} {zeta}"
                );
            }
        }
    }
}

#[test]
fn area_preserving_methods_have_unit_determinant() {
    let samples = [0.01, 0.1, 0.5, 1.0, 1.5, 1.9, 2.5, 4.0];
    for method in ["symplectic-euler", "velocity-verlet", "implicit-midpoint"] {
        let m = by_name(method).unwrap();
        for s in samples {
            let d = amplification(m.as_ref(), s, 0.0).unwrap().determinant();
            assert!((d - 1.0).abs() < 1e-12, "{method} at w dt {s}: det {d}");
        }
    }
    // det = |R(i w dt)|^2: RK4 differs from 1 by (w dt)^6 / 72, so sample from 0.1.
    for method in ["forward-euler", "heun", "rk4", "backward-euler"] {
        let m = by_name(method).unwrap();
        for s in &samples[1..] {
            let d = amplification(m.as_ref(), *s, 0.0).unwrap().determinant();
            assert!((d - 1.0).abs() > 1e-9, "{method} at w dt {s}: det {d}");
        }
    }
}

#[test]
fn bdf2_uses_its_companion_matrix() {
    let m = by_name("bdf2").unwrap();
    let a = amplification(m.as_ref(), 0.7, 0.2).unwrap();
    assert_eq!(a.matrix.nrows(), 4);
    // Analytic: roots of (3/2 - z) mu^2 - 2 mu + 1/2 for z = -0.14 +- i 0.7 sqrt(0.96).
    let z = Complex64::new(-0.14, 0.7 * 0.96f64.sqrt());
    let (a2, a1, a0) = (1.5 - z, Complex64::new(-2.0, 0.0), Complex64::new(0.5, 0.0));
    let disc = (a1 * a1 - 4.0 * a2 * a0).sqrt();
    let rho: f64 = ((-a1 + disc) / (2.0 * a2))
        .norm()
        .max(((-a1 - disc) / (2.0 * a2)).norm());
    assert!(
        (a.spectral_radius() - rho).abs() < 1e-10,
        "{} vs {rho}",
        a.spectral_radius()
    );
}

#[test]
fn forward_euler_boundary_is_the_unit_circle_around_minus_one() {
    let rk = first_order_method("forward-euler").unwrap();
    let grid = RegionGrid::sample((-3.0, 1.0), (-2.0, 2.0), 81, 81, &mut |x, y| {
        Ok(probed_r(&rk, Complex64::new(x, y)).norm())
    })
    .unwrap();
    let lines = contour(&grid, 1.0);
    assert_eq!(lines.len(), 1, "one closed boundary");
    assert!(lines[0].len() > 100);
    for &(x, y) in &lines[0] {
        let r = ((x + 1.0).powi(2) + y * y).sqrt();
        assert!((r - 1.0).abs() < 5e-3, "({x}, {y}) at radius {r}");
    }
}

/// Closed forms of `|R|` on the damped oscillator ray `z = s (-zeta + i sqrt(1 - zeta^2))`:
/// backward Euler `R = 1 / (1 - z)`, implicit midpoint `R = (1 + z/2) / (1 - z/2)`, BDF2 the
/// larger root of `(3/2 - z) mu^2 - 2 mu + 1/2`.
fn z_on_ray(s: f64, zeta: f64) -> Complex64 {
    Complex64::new(-zeta * s, s * (1.0 - zeta * zeta).sqrt())
}

fn bdf2_radius(z: Complex64) -> f64 {
    let (a2, a1, a0) = (1.5 - z, Complex64::new(-2.0, 0.0), Complex64::new(0.5, 0.0));
    let disc = (a1 * a1 - 4.0 * a2 * a0).sqrt();
    ((-a1 + disc) / (2.0 * a2))
        .norm()
        .max(((-a1 - disc) / (2.0 * a2)).norm())
}

#[test]
fn backward_euler_and_bdf2_are_l_stable_and_implicit_midpoint_is_not() {
    let be = by_name("backward-euler").unwrap();
    let lbe = by_name("linearized-backward-euler").unwrap();
    let bdf2 = by_name("bdf2").unwrap();
    let im = by_name("implicit-midpoint").unwrap();
    for zeta in [0.0, 0.3, 0.7] {
        let mut previous = (f64::INFINITY, f64::INFINITY);
        for s in [1e1, 1e2, 1e3, 1e4, 1e5] {
            let z = z_on_ray(s, zeta);
            let r_be = oscillator_radius(be.as_ref(), s, zeta).unwrap();
            let r_lbe = oscillator_radius(lbe.as_ref(), s, zeta).unwrap();
            let r_bdf2 = oscillator_radius(bdf2.as_ref(), s, zeta).unwrap();
            let r_im = oscillator_radius(im.as_ref(), s, zeta).unwrap();
            let be_exact = 1.0 / (1.0 - z).norm();
            let im_exact = ((1.0 + z / 2.0) / (1.0 - z / 2.0)).norm();
            let bdf2_exact = bdf2_radius(z);
            for (name, probed, exact) in [
                ("backward-euler", r_be, be_exact),
                ("linearized-backward-euler", r_lbe, be_exact),
                ("bdf2", r_bdf2, bdf2_exact),
                ("implicit-midpoint", r_im, im_exact),
            ] {
                assert!(
                    (probed - exact).abs() <= 1e-9 * exact,
                    "{name} at w dt {s}, zeta {zeta}: probed {probed}, exact {exact}"
                );
            }
            // |R| -> 0: backward Euler like 1 / (w dt), BDF2 like 1 / sqrt(2 w dt).
            assert!(r_be <= 1.0 / s, "backward Euler {r_be} at {s}");
            assert!(r_bdf2 <= 1.05 / (2.0 * s).sqrt(), "BDF2 {r_bdf2} at {s}");
            assert!(
                r_be < previous.0 && r_bdf2 < previous.1,
                "not decreasing at {s}"
            );
            previous = (r_be, r_bdf2);
            // Implicit midpoint: |R|^2 = (1 - zeta s + s^2/4) / (1 + zeta s + s^2/4) -> 1.
            assert!(
                1.0 - r_im <= 2.0 * zeta / s + 1e-12,
                "implicit midpoint {r_im} at {s}"
            );
            if zeta == 0.0 {
                assert!((r_im - 1.0).abs() < 1e-9, "implicit midpoint {r_im} at {s}");
            }
        }
    }
}

#[test]
fn bdf2_damps_less_than_backward_euler_at_the_same_dt() {
    let be = by_name("backward-euler").unwrap();
    let bdf2 = by_name("bdf2").unwrap();
    for zeta in [0.0, 0.05, 0.3, 0.7, 0.95] {
        for e in -2..=4 {
            for mant in [1.0, 3.0] {
                let s = mant * 10f64.powi(e);
                let r_be = oscillator_radius(be.as_ref(), s, zeta).unwrap();
                let r_bdf2 = oscillator_radius(bdf2.as_ref(), s, zeta).unwrap();
                assert!(
                    r_bdf2 > r_be,
                    "w dt {s}, zeta {zeta}: BDF2 {r_bdf2} <= backward Euler {r_be}"
                );
            }
        }
    }
}
