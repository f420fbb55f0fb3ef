//! Error-controlled runs allocate nothing per accepted or rejected step, frames included:
//! every allocation happens in the set-up before the first step is observed.
#[path = "common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;
use timestep_integrators::{
    embedded_pair, simulate_adaptive, AdaptiveOptions, Observation, Tolerances,
};

#[test]
fn accepted_and_rejected_steps_allocate_nothing() {
    // cloth-8 is held by stability: the controller rejects steps all along the run.
    let sc = timestep_scenes::builtin("cloth-8").unwrap();
    for name in ["bs3", "dopri5", "tsit5"] {
        let rk = embedded_pair(name).unwrap();
        let mut state = sc.initial.clone();
        let options = AdaptiveOptions {
            frame_interval: Some(1.0 / 60.0),
            ..AdaptiveOptions::new(Tolerances::new(1e-3, 1e-3).unwrap(), 0.5, Some(1.0))
        };
        let (mut at_first, mut at_last, mut frames) = (None, 0, 0);
        let s = simulate_adaptive(&sc.system, &rk, &mut state, &options, &mut |o, _| match o {
            Observation::Step(1) => at_first = Some(allocations()),
            Observation::Step(_) => at_last = allocations(),
            Observation::Frame(_) => frames += 1,
        })
        .unwrap();
        let first = at_first.expect("a first step");
        assert!(
            s.accepted_steps > 100 && s.rejected_steps > 3,
            "{name}: {s:?}"
        );
        assert_eq!(frames, 31, "{name}");
        assert_eq!(
            at_last - first,
            0,
            "{name}: {} allocations over {} accepted and {} rejected steps",
            at_last - first,
            s.accepted_steps,
            s.rejected_steps
        );
    }
}
