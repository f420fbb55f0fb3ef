//! XPBD's tethers and coloured order (issue 27): what tethers guarantee, that a slack too
//! large to bind gives plain XPBD's bits, the same bits on one and two threads, the refusals.
use timestep_integrators::{
    by_name_configured, ConstraintOrder, Integrator, IntegratorError, MethodSettings, Xpbd,
};
use timestep_model::{Particles, Spring, SpringForce, State, System};
use timestep_scenes::{builtin, Scene};

fn run(scene: &Scene, method: &Xpbd, dt: f64, steps: usize) -> State {
    let mut stepper = method.init(&scene.system).unwrap();
    let mut state = scene.initial.clone();
    for _ in 0..steps {
        stepper.step(&scene.system, &mut state, dt).unwrap();
    }
    assert!(state.is_finite());
    state
}

fn xpbd(tethers: Option<f64>, order: ConstraintOrder) -> Xpbd {
    Xpbd {
        iterations: 2,
        tethers,
        order,
        ..Xpbd::default()
    }
}

#[test]
fn a_slack_of_1e9_gives_xpbds_bits_without_tethers() {
    let cloth = builtin("cloth-16").unwrap();
    for order in ConstraintOrder::ALL {
        let plain = run(&cloth, &xpbd(None, order), 1.0 / 600.0, 60);
        let loose = run(&cloth, &xpbd(Some(1e9), order), 1.0 / 600.0, 60);
        assert_eq!(plain, loose, "{order:?}");
    }
}

#[test]
fn on_chain_16_no_free_particle_ends_a_step_farther_than_d_from_its_pin() {
    // chain-16 at 1/60 s (one substep a frame) stretches far without tethers.
    let chain = builtin("chain-16").unwrap();
    let slack = 1.02;
    let x0 = chain.initial.x.clone();
    let method = xpbd(Some(slack), ConstraintOrder::Scene);
    let mut stepper = method.init(&chain.system).unwrap();
    let mut state = chain.initial.clone();
    let mut stretched_without = false;
    let mut plain = chain.initial.clone();
    let mut plain_stepper = xpbd(None, ConstraintOrder::Scene)
        .init(&chain.system)
        .unwrap();
    let dist = |x: &[f64], i: usize| {
        (0..3)
            .map(|k| (x[3 * i + k] - x[k]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    for step in 0..120 {
        stepper.step(&chain.system, &mut state, 1.0 / 60.0).unwrap();
        plain_stepper
            .step(&chain.system, &mut plain, 1.0 / 60.0)
            .unwrap();
        for i in 1..16 {
            let d = slack * dist(&x0, i);
            let l = dist(&state.x, i);
            assert!(
                l <= d * (1.0 + 1e-12),
                "step {step}, particle {i}: {l} > D = {d}"
            );
            stretched_without |= dist(&plain.x, i) > d;
        }
    }
    assert!(
        stretched_without,
        "plain xpbd never stretched past D: the test checks nothing"
    );
}

#[cfg(feature = "parallel")]
#[test]
fn cloth_64_gives_the_same_bits_on_one_and_two_threads() {
    let cloth = builtin("cloth-64").unwrap();
    for order in ConstraintOrder::ALL {
        for tethers in [None, Some(1.0)] {
            let method = xpbd(tethers, order);
            let in_pool = |threads| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                pool.install(|| run(&cloth, &method, 1.0 / 600.0, 10))
            };
            assert_eq!(in_pool(1), in_pool(2), "{order:?}, tethers {tethers:?}");
        }
    }
}

#[test]
fn tethers_and_orders_where_they_do_not_apply_are_refused() {
    let settings = |tethers, order| MethodSettings {
        tethers,
        order,
        ..MethodSettings::default()
    };
    let err = |name, s: MethodSettings| by_name_configured(name, &s).err();
    assert_eq!(
        err("rk4", settings(Some(1.0), None)),
        Some(IntegratorError::NoTethers { name: "rk4".into() })
    );
    assert_eq!(
        err("bdf2", settings(None, Some(ConstraintOrder::Coloured))),
        Some(IntegratorError::NoOrder {
            name: "bdf2".into()
        })
    );
    for slack in [0.5, f64::INFINITY, -1.0] {
        assert_eq!(
            err("xpbd", settings(Some(slack), None)),
            Some(IntegratorError::BadTetherSlack { slack })
        );
    }
    let nan = err("xpbd", settings(Some(f64::NAN), None));
    assert!(
        matches!(nan, Some(IntegratorError::BadTetherSlack { slack }) if slack.is_nan()),
        "{nan:?}"
    );
    let method = by_name_configured(
        "xpbd",
        &settings(Some(1.0), Some(ConstraintOrder::Coloured)),
    )
    .unwrap();
    assert_eq!(
        (method.tethers(), method.constraint_order()),
        (Some(1.0), Some(ConstraintOrder::Coloured))
    );
    // Set up directly, a bad slack and a system without pins are refused by `init`.
    let mut free = System::new(Particles::new(vec![1.0, 1.0], &[]).unwrap());
    free.add_force(SpringForce::new(vec![Spring::new(0, 1, 10.0, 1.0)]))
        .unwrap();
    let init = |m: Xpbd, s: &System| m.init(s).err();
    assert_eq!(
        init(xpbd(Some(1.0), ConstraintOrder::Scene), &free),
        Some(IntegratorError::TethersWithoutPins)
    );
    assert!(init(xpbd(None, ConstraintOrder::Scene), &free).is_none());
    let chain = builtin("chain-4").unwrap();
    assert_eq!(
        init(xpbd(Some(0.9), ConstraintOrder::Scene), &chain.system),
        Some(IntegratorError::BadTetherSlack { slack: 0.9 })
    );
}
