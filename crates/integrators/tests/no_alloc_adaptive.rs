//! Error-controlled runs allocate nothing per accepted or rejected step, frames included:
//! every allocation happens in the set-up before the initial state is observed. The counted
//! window runs from that observation (`Step(0)`, before the first trial step) to the last
//! one, so every step of the run, each rejection included, falls inside it.
//!
//! The counter (`common/counting_alloc.rs`) sees this thread only; an error-controlled run
//! starts no other thread.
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
            Observation::Step(0) => at_first = Some(allocations()),
            Observation::Step(_) => at_last = allocations(),
            Observation::Frame(_) => {
                frames += 1;
                at_last = allocations();
            }
        })
        .unwrap();
        let first = at_first.expect("the initial state observed");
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
