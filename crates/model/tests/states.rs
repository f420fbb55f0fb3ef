//! `System::validate_state`: each way a state can fail to fit its system is its own typed
//! error, naming the array, the entry and the value (docs/errors.md, "Library calls").
use timestep_model::*;

/// p0 pinned at the origin, p1 free at (1, 0, 0) on a spring with rest length 1 m.
fn pair() -> (System, State) {
    let mut system = System::new(Particles::new(vec![1.0, 1.0], &[0]).unwrap());
    system
        .add_force(SpringForce::new(vec![Spring::new(0, 1, 10.0, 1.0)]))
        .unwrap();
    let state = State::at_rest(vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0]).unwrap();
    (system, state)
}

#[test]
fn a_valid_state_passes() {
    let (system, state) = pair();
    assert_eq!(system.validate_state(&state), Ok(()));
}

#[test]
fn non_finite_positions_velocities_and_time_are_named() {
    let (system, good) = pair();
    for (what, index, value) in [
        ("positions", 4, f64::NAN),
        ("positions", 0, f64::INFINITY),
        ("velocities", 3, f64::NEG_INFINITY),
        ("velocities", 5, f64::NAN),
        ("time", 0, f64::NAN),
        ("time", 0, f64::INFINITY),
    ] {
        let mut state = good.clone();
        match what {
            "positions" => state.x[index] = value,
            "velocities" => state.v[index] = value,
            _ => state.t = value,
        }
        match system.validate_state(&state) {
            Err(ModelError::NonFinite {
                what: got,
                index: at,
                value: v,
            }) => {
                assert_eq!((got, at), (what, index));
                assert_eq!(v.to_bits(), value.to_bits(), "{what}[{index}]");
            }
            other => panic!("{what}[{index}] = {value}: {other:?}"),
        }
    }
}

#[test]
fn the_first_non_finite_entry_is_the_one_named() {
    let (system, mut state) = pair();
    state.x[5] = f64::NAN;
    state.x[2] = f64::INFINITY;
    state.v[0] = f64::NAN;
    assert!(matches!(
        system.validate_state(&state),
        Err(ModelError::NonFinite { what: "positions", index: 2, value }) if value == f64::INFINITY
    ));
}

#[test]
fn a_moving_pinned_particle_is_refused_and_a_moving_free_one_is_not() {
    let (system, good) = pair();
    for k in 0..3 {
        let mut state = good.clone();
        state.v[k] = 1e-300; // any non-zero velocity, however small
        assert_eq!(
            system.validate_state(&state),
            Err(ModelError::PinnedVelocity { index: 0 }),
            "component {k}"
        );
        let mut state = good.clone();
        state.v[3 + k] = 5.0;
        assert_eq!(system.validate_state(&state), Ok(()), "free component {k}");
    }
    // Negative zero is zero: a pinned particle at rest may carry it.
    let mut state = good.clone();
    state.v[1] = -0.0;
    assert_eq!(system.validate_state(&state), Ok(()));
}

#[test]
fn the_messages_name_what_is_wrong() {
    let (system, mut state) = pair();
    state.v[4] = f64::NAN;
    let message = system.validate_state(&state).unwrap_err().to_string();
    assert_eq!(message, "velocities[4] is not finite (NaN)");
    let (system, mut state) = pair();
    state.v[0] = 2.0;
    let message = system.validate_state(&state).unwrap_err().to_string();
    assert_eq!(message, "particle 0 is pinned but has non-zero velocity");
}
