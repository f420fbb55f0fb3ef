//! `simulate_scheduled`, the one entry of both schedules: the same steps, summary, observed
//! states and bits as `simulate_observed` (fixed dt) and `simulate_adaptive` (error control),
//! and one meaning of `diverged`.
use timestep_integrators::{
    by_name, embedded_pair, simulate_adaptive, simulate_observed, simulate_scheduled,
    AdaptiveOptions, AdaptiveSchedule, Observation, RunOptions, RunPlan, Schedule,
    ScheduledSummary, Stepping, Tolerances,
};
use timestep_model::State;

fn chain() -> timestep_scenes::Scene {
    timestep_scenes::load("chain-8").unwrap()
}

#[test]
fn a_fixed_schedule_is_simulate_observed() {
    let scene = chain();
    let scale = Some(scene.energy_scale());
    for (method, dt) in [
        ("symplectic-euler", 0.002),
        ("rk4", 0.05),
        ("backward-euler", 0.01),
    ] {
        let m = by_name(method).unwrap();
        let (mut a, mut b) = (scene.initial.clone(), scene.initial.clone());
        let (mut seen_a, mut seen_b) = (Vec::<(usize, State, f64)>::new(), Vec::new());
        let mut stepper = m.init(&scene.system).unwrap();
        let options = RunOptions::new(dt, 1.0, scale);
        let old = simulate_observed(
            &scene.system,
            stepper.as_mut(),
            &mut a,
            &options,
            &mut |k, s, e| seen_a.push((k, s.clone(), e.energy)),
        )
        .unwrap();
        let mut stepper = m.init(&scene.system).unwrap();
        let plan = RunPlan::new(Schedule::Fixed { dt }, 1.0, scale);
        let new = simulate_scheduled(
            &scene.system,
            Stepping::Stepper(stepper.as_mut()),
            &mut b,
            &plan,
            &mut |o, s, e| {
                let Observation::Step(k) = o else {
                    panic!("a frame at a fixed dt")
                };
                seen_b.push((k, s.clone(), e.expect("a fixed dt knows the energy").energy))
            },
        )
        .unwrap();
        assert_eq!(new, ScheduledSummary::Fixed(old.clone()), "{method}");
        assert_eq!(new.diverged(), old.diverged());
        assert_eq!(a, b, "{method}");
        assert_eq!(seen_a, seen_b, "{method}");
    }
}

#[test]
fn an_adaptive_schedule_is_simulate_adaptive() {
    let scene = chain();
    let scale = Some(scene.energy_scale());
    let tolerances = Tolerances::new(1e-6, 1e-9).unwrap();
    for name in ["bs3", "dopri5", "tsit5"] {
        let rk = embedded_pair(name).unwrap();
        let (mut a, mut b) = (scene.initial.clone(), scene.initial.clone());
        let (mut seen_a, mut seen_b) = (Vec::new(), Vec::new());
        let options = AdaptiveOptions {
            frame_interval: Some(0.1),
            ..AdaptiveOptions::new(tolerances, 1.0, scale)
        };
        let old = simulate_adaptive(&scene.system, &rk, &mut a, &options, &mut |o, s| {
            seen_a.push((o, s.clone()))
        })
        .unwrap();
        let schedule = Schedule::Adaptive(AdaptiveSchedule {
            frame_interval: Some(0.1),
            ..AdaptiveSchedule::new(tolerances)
        });
        let plan = RunPlan::new(schedule, 1.0, scale);
        let new = simulate_scheduled(
            &scene.system,
            Stepping::Pair(&rk),
            &mut b,
            &plan,
            &mut |o, s, e| {
                assert!(e.is_none());
                seen_b.push((o, s.clone()))
            },
        )
        .unwrap();
        assert_eq!(
            plan.adaptive_options(&AdaptiveSchedule {
                frame_interval: Some(0.1),
                ..AdaptiveSchedule::new(tolerances)
            }),
            options
        );
        assert_eq!(new, ScheduledSummary::Adaptive(old.clone()), "{name}");
        assert_eq!(new.diverged(), old.diverged());
        assert_eq!(a, b, "{name}");
        assert_eq!(seen_a, seen_b, "{name}");
    }
}

#[test]
fn a_stepper_cannot_run_an_adaptive_schedule() {
    let scene = chain();
    let mut stepper = by_name("rk4").unwrap().init(&scene.system).unwrap();
    let tolerances = Tolerances::new(1e-3, 1e-6).unwrap();
    let plan = RunPlan::new(
        Schedule::Adaptive(AdaptiveSchedule::new(tolerances)),
        1.0,
        None,
    );
    let mut state = scene.initial.clone();
    let err = simulate_scheduled(
        &scene.system,
        Stepping::Stepper(stepper.as_mut()),
        &mut state,
        &plan,
        &mut |_, _, _| {},
    )
    .unwrap_err();
    assert!(err.to_string().contains("no error estimate"), "{err}");
}
