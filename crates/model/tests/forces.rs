//! Forces against finite differences, conservation of momentum, and bad input.
use proptest::prelude::*;
use timestep_model::*;

fn snapshot<'a>(x: &'a [f64], v: &'a [f64], mass: &'a [f64]) -> Snapshot<'a> {
    Snapshot { x, v, t: 0.0, mass }
}

/// Three particles in general position, keeping every pair at least 0.2 m apart.
fn configuration() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    (
        prop::collection::vec(-1.0f64..1.0, 9),
        prop::collection::vec(-2.0f64..2.0, 9),
    )
        .prop_filter("particles too close", |(x, _)| {
            (0..3).all(|i| {
                (0..i).all(|j| {
                    let d: f64 = (0..3).map(|k| (x[3 * i + k] - x[3 * j + k]).powi(2)).sum();
                    d.sqrt() > 0.2
                })
            })
        })
}

fn forces_under_test() -> Vec<Box<dyn Force>> {
    vec![
        Box::new(SpringForce::new(vec![
            Spring::new(0, 1, 7.0, 0.6),
            Spring::new(1, 2, 3.0, 0.0),
            Spring::new(2, 0, 50.0, 1.3),
        ])),
        Box::new(SpringDamping::new(vec![
            DampedPair::new(0, 1, 0.7),
            DampedPair::new(2, 1, 2.0),
        ])),
        Box::new(Drag::new(0.3)),
        Box::new(Gravity::standard()),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn jacobians_match_central_differences((x, v) in configuration()) {
        let mass = [1.0, 0.5, 2.0];
        for force in forces_under_test() {
            let check = check_force_jacobian(force.as_ref(), &snapshot(&x, &v, &mass), 1e-6);
            prop_assert!(check.max_error() < 1e-6, "{}: {:?}", force.name(), check);
        }
    }

    #[test]
    fn internal_forces_conserve_momentum((x, v) in configuration()) {
        let mass = [1.0, 0.5, 2.0];
        for force in forces_under_test().into_iter().take(2) {
            let mut f = vec![0.0; 9];
            force.add_forces(&snapshot(&x, &v, &mass), &mut f);
            let scale: f64 = f.iter().map(|a| a.abs()).fold(1.0, f64::max);
            for k in 0..3 {
                let sum = f[k] + f[3 + k] + f[6 + k];
                prop_assert!(sum.abs() <= 1e-14 * scale, "{}: sum {sum}", force.name());
            }
        }
    }

    #[test]
    fn spring_potential_is_minus_the_integral_of_force((x, _v) in configuration()) {
        // F = -grad U: compare the force with central differences of the potential energy.
        let mass = [1.0, 0.5, 2.0];
        let zero = [0.0; 9];
        let force = &forces_under_test()[0];
        let mut f = vec![0.0; 9];
        force.add_forces(&snapshot(&x, &zero, &mass), &mut f);
        let h = 1e-6;
        for c in 0..9 {
            let mut xp = x.clone();
            xp[c] += h;
            let mut xm = x.clone();
            xm[c] -= h;
            let du = (force.potential_energy(&snapshot(&xp, &zero, &mass))
                - force.potential_energy(&snapshot(&xm, &zero, &mass))) / (2.0 * h);
            prop_assert!((f[c] + du).abs() < 1e-5 * (1.0 + f[c].abs()));
        }
    }
}

/// Forces and potential energy in one pass against the two passes, bit for bit: per force,
/// and through `System` (pinned particle 0, the coincident configuration included).
fn assert_one_pass_matches_two(x: &[f64], v: &[f64], mass: &[f64]) -> Result<(), TestCaseError> {
    let s = snapshot(x, v, mass);
    let mut system = System::new(Particles::new(mass.to_vec(), &[0]).unwrap());
    for force in forces_under_test() {
        let (mut f1, mut f2) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        let u1 = force.add_forces_and_potential(&s, &mut f1);
        force.add_forces(&s, &mut f2);
        let u2 = force.potential_energy(&s);
        prop_assert_eq!(u1.to_bits(), u2.to_bits(), "{}: energy", force.name());
        prop_assert!(
            f1.iter().zip(&f2).all(|(a, b)| a.to_bits() == b.to_bits()),
            "{}",
            force.name()
        );
        system.add_boxed_force(force).unwrap();
    }
    let (mut a1, mut a2) = (vec![0.0; x.len()], vec![0.0; x.len()]);
    let u1 = system.accelerations_and_potential_at(x, v, 0.0, &mut a1);
    system.accelerations_at(x, v, 0.0, &mut a2);
    let u2 = system.potential_energy_at(x, v, 0.0);
    prop_assert_eq!(u1.to_bits(), u2.to_bits());
    prop_assert!(a1.iter().zip(&a2).all(|(a, b)| a.to_bits() == b.to_bits()));
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn forces_and_potential_in_one_pass_match_two_passes((x, v) in configuration()) {
        assert_one_pass_matches_two(&x, &v, &[1.0, 0.5, 2.0])?;
    }
}

#[test]
fn one_pass_matches_two_at_coincident_ends() {
    // Particles 0 and 1 coincide: the L > 0 spring has zero force but energy k L^2 / 2.
    let x = [0.3, 0.2, 0.1, 0.3, 0.2, 0.1, 1.0, -1.0, 0.5];
    let v = [0.0, 0.0, 0.0, 1.0, 2.0, 3.0, -1.0, 0.0, 1.0];
    assert_one_pass_matches_two(&x, &v, &[1.0, 0.5, 2.0]).unwrap();
    let spring = Spring::new(0, 1, 7.0, 0.6);
    let (f, u) = spring.force_and_energy(&Vector3::zeros());
    assert_eq!((f, u), (Vector3::zeros(), 0.5 * 7.0 * 0.36));
}

#[test]
fn gravity_ignores_pinned_particles_and_weighs_free_ones() {
    let p = Particles::new(vec![2.0, 3.0], &[0]).unwrap();
    let mut sys = System::new(p);
    sys.add_force(Gravity::standard()).unwrap();
    let s = State::at_rest(vec![0.0, 0.0, 0.0, 0.0, 2.0, 0.0]).unwrap();
    let mut f = vec![0.0; 6];
    sys.forces(&s, &mut f);
    assert_eq!(f, vec![0.0, 0.0, 0.0, 0.0, -9.81 * 3.0, 0.0]);
    assert!((sys.potential_energy(&s) - 3.0 * 9.81 * 2.0).abs() < 1e-12);
}

#[test]
fn linear_spring_is_defined_at_zero_separation() {
    let spring = SpringForce::new(vec![Spring::new(0, 1, 4.0, 0.0)]);
    let x = [0.5; 6];
    let v = [0.0; 6];
    let mass = [1.0, 1.0];
    let mut f = vec![0.0; 6];
    spring.add_forces(&snapshot(&x, &v, &mass), &mut f);
    assert!(f.iter().all(|&a| a == 0.0));
    let check = check_force_jacobian(&spring, &snapshot(&x, &v, &mass), 1e-6);
    assert!(check.max_error() < 1e-9);
}

#[test]
fn coincident_ends_with_rest_length_give_zero_force_not_nan() {
    let spring = SpringForce::new(vec![Spring::new(0, 1, 4.0, 1.0)]);
    let x = [0.5; 6];
    let v = [1.0; 6];
    let mass = [1.0, 1.0];
    let mut f = vec![0.0; 6];
    spring.add_forces(&snapshot(&x, &v, &mass), &mut f);
    SpringDamping::new(vec![DampedPair::new(0, 1, 1.0)])
        .add_forces(&snapshot(&x, &v, &mass), &mut f);
    assert!(f.iter().all(|&a| a == 0.0));
    assert!(matches!(
        spring.validate_positions(&x),
        Err(ModelError::CoincidentEnds { index: 0, .. })
    ));
}

#[test]
fn bad_models_are_typed_errors() {
    assert!(matches!(
        Particles::new(vec![1.0, 0.0], &[]),
        Err(ModelError::InvalidMass { index: 1, .. })
    ));
    assert!(matches!(
        Particles::new(vec![1.0, -2.0], &[]),
        Err(ModelError::InvalidMass { index: 1, .. })
    ));
    assert!(matches!(
        Particles::new(vec![1.0, f64::NAN], &[]),
        Err(ModelError::InvalidMass { index: 1, .. })
    ));
    // A pinned particle's mass is irrelevant: zero is accepted there.
    assert!(Particles::new(vec![0.0, 1.0], &[0]).is_ok());
    assert!(matches!(
        Particles::new(vec![1.0], &[3]),
        Err(ModelError::IndexOutOfRange { index: 3, .. })
    ));
    assert_eq!(Particles::new(vec![], &[]), Err(ModelError::Empty));

    let mut sys = System::new(Particles::new(vec![1.0, 1.0], &[]).unwrap());
    assert!(matches!(
        sys.add_force(SpringForce::new(vec![Spring::new(0, 2, 1.0, 1.0)])),
        Err(ModelError::IndexOutOfRange {
            index: 2,
            count: 2,
            ..
        })
    ));
    assert!(matches!(
        sys.add_force(SpringForce::new(vec![Spring::new(1, 1, 1.0, 1.0)])),
        Err(ModelError::SelfSpring { particle: 1, .. })
    ));
    assert!(matches!(
        sys.add_force(SpringForce::new(vec![Spring::new(
            0,
            1,
            f64::INFINITY,
            1.0
        )])),
        Err(ModelError::InvalidParameter {
            field: "k (N/m)",
            ..
        })
    ));
    assert!(matches!(
        sys.add_force(Drag::new(-1.0)),
        Err(ModelError::InvalidParameter { what: "drag", .. })
    ));
    sys.add_force(SpringForce::new(vec![Spring::new(0, 1, 1.0, 1.0)]))
        .unwrap();
    let coincident = State::at_rest(vec![0.0; 6]).unwrap();
    assert!(matches!(
        sys.validate_state(&coincident),
        Err(ModelError::CoincidentEnds { .. })
    ));
    let short = State::at_rest(vec![0.0; 3]).unwrap();
    assert!(matches!(
        sys.validate_state(&short),
        Err(ModelError::DimensionMismatch {
            expected: 6,
            found: 3,
            ..
        })
    ));
}

#[test]
fn energy_and_momentum_of_a_moving_pair() {
    let mut sys = System::new(Particles::new(vec![1.0, 2.0], &[]).unwrap());
    sys.add_force(SpringForce::new(vec![Spring::new(0, 1, 10.0, 1.0)]))
        .unwrap();
    let s = State::new(
        vec![0.0, 0.0, 0.0, 1.5, 0.0, 0.0],
        vec![1.0, 0.0, 0.0, 0.0, -1.0, 0.0],
    )
    .unwrap();
    assert!((sys.kinetic_energy(&s) - 1.5).abs() < 1e-15);
    assert!((sys.potential_energy(&s) - 0.5 * 10.0 * 0.25).abs() < 1e-15);
    assert_eq!(sys.momentum(&s), [1.0, -2.0, 0.0]);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn definite_spring_blocks_are_exact_when_stretched_and_never_positive(
        d in prop::collection::vec(-1.0f64..1.0, 3),
        probe in prop::collection::vec(-1.0f64..1.0, 3),
        rest in 0.0f64..2.0,
    ) {
        let d = Vector3::new(d[0], d[1], d[2]);
        prop_assume!(d.norm() > 1e-3);
        let spring = Spring::new(0, 1, 30.0, rest);
        let (_, exact) = spring.force_and_block(&d);
        let definite = spring.definite_block(&d);
        let p = Vector3::new(probe[0], probe[1], probe[2]);
        // x^T B x <= 0 for every x: the stiffness never pushes outwards.
        prop_assert!((p.transpose() * definite * p)[(0, 0)] <= 1e-12);
        if d.norm() >= rest {
            prop_assert!((exact - definite).norm() < 1e-12);
        }
    }

    #[test]
    fn damping_forces_are_minus_the_velocity_gradient_of_the_dissipation((x, v) in configuration()) {
        let mass = [1.0, 0.5, 2.0];
        let dampers: Vec<Box<dyn Force>> = vec![
            Box::new(SpringDamping::new(vec![DampedPair::new(0, 1, 0.7), DampedPair::new(2, 1, 2.0)])),
            Box::new(Drag::new(0.3)),
        ];
        for force in dampers {
            let mut f = vec![0.0; 9];
            force.add_forces(&snapshot(&x, &v, &mass), &mut f);
            let h = 1e-6;
            for c in 0..9 {
                let (mut vp, mut vm) = (v.clone(), v.clone());
                vp[c] += h;
                vm[c] -= h;
                let dr = (force.dissipation(&snapshot(&x, &vp, &mass)) - force.dissipation(&snapshot(&x, &vm, &mass))) / (2.0 * h);
                prop_assert!((f[c] + dr).abs() < 1e-6 * (1.0 + f[c].abs()), "{}: {} vs {}", force.name(), f[c], -dr);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// `add_forces_potential_and_power` adds the bits of `add_forces_and_potential` and
    /// returns `F_damp . v` of the force it just added (to round-off): 0 without velocity
    /// dependence, and for a velocity-dependent force that does not override it, `None`.
    #[test]
    fn forces_potential_and_power_keep_the_forces_bits_and_give_f_dot_v(
        (x, v) in configuration(),
        pinned in 0usize..4,
    ) {
        // One particle pinned (infinite mass) or none (pinned = 3).
        let mut mass = vec![1.0, 0.5, 2.0];
        if pinned < 3 {
            mass[pinned] = f64::INFINITY;
        }
        for force in forces_under_test() {
            let s = snapshot(&x, &v, &mass);
            let (mut f1, mut f2) = (vec![0.1; 9], vec![0.1; 9]);
            let u1 = force.add_forces_and_potential(&s, &mut f1);
            let (u2, power) = force.add_forces_potential_and_power(&s, &mut f2);
            prop_assert_eq!(u1.to_bits(), u2.to_bits(), "{}", force.name());
            for c in 0..9 {
                prop_assert_eq!(f1[c].to_bits(), f2[c].to_bits(), "{}", force.name());
            }
            let mut alone = vec![0.0; 9];
            force.add_forces(&s, &mut alone);
            let expected: f64 = alone.iter().zip(&v).map(|(f, v)| f * v).sum();
            // Round-off bound of that sum (its terms may cancel: f_j = -f_i).
            let scale: f64 = alone.iter().zip(&v).map(|(f, v)| (f * v).abs()).sum();
            let power = power.expect("every built-in force reports its power");
            if force.depends_on_velocity() {
                prop_assert!(expected < 0.0, "{}: passive damping takes energy", force.name());
                prop_assert!(
                    (power - expected).abs() <= 1e-12 * scale,
                    "{}: {} against F . v = {}", force.name(), power, expected
                );
            } else {
                prop_assert_eq!(power, 0.0, "{}", force.name());
            }
        }
    }
}

/// A velocity-dependent force that keeps the default reports its power as unknown.
#[test]
fn a_damping_force_without_the_method_reports_no_power() {
    struct Viscous;
    impl Force for Viscous {
        fn name(&self) -> &'static str {
            "viscous"
        }
        fn validate(&self, _n: usize) -> Result<(), ModelError> {
            Ok(())
        }
        fn add_forces(&self, s: &Snapshot, f: &mut [f64]) {
            for (f, v) in f.iter_mut().zip(s.v) {
                *f -= v;
            }
        }
        fn depends_on_velocity(&self) -> bool {
            true
        }
    }
    let (x, v, mass) = ([0.0; 3], [1.0, 2.0, 3.0], [1.0]);
    let mut f = [0.0; 3];
    let (u, power) = Viscous.add_forces_potential_and_power(&snapshot(&x, &v, &mass), &mut f);
    assert_eq!((u, power), (0.0, None));
    assert_eq!(f, [-1.0, -2.0, -3.0]);
    let mut sys = System::new(Particles::new(vec![1.0], &[]).unwrap());
    sys.add_force(Viscous).unwrap();
    sys.add_force(Drag::new(0.5)).unwrap();
    let mut f = [0.0; 3];
    let (_, power) = sys.forces_potential_and_damping_power_at(&x, &v, 0.0, &mut f);
    assert_eq!(power, None, "one unknown power makes the system's unknown");
}
