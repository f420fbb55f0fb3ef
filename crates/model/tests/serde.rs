#![cfg(feature = "serde")]
//! The `serde` feature (off by default; `.ci/run` tests it with `--features
//! timestep-model/serde`): a `State` written as JSON and read back is the same state, bit for
//! bit, and the JSON names its fields `x`, `v` and `t`.
use timestep_model::State;

#[test]
fn a_state_round_trips_through_json_bit_for_bit() {
    let state = State {
        x: vec![0.1, -2.5e-300, 1.0 / 3.0, f64::MAX, -0.0, 7.0],
        v: vec![1e-12, 0.2, -0.3, 4.0, f64::MIN_POSITIVE, -1.0 / 7.0],
        t: 1.0 / 60.0,
    };
    let json = serde_json::to_string(&state).unwrap();
    let value: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(value["t"], 1.0 / 60.0, "{json}");
    assert_eq!(value["x"].as_array().map(Vec::len), Some(6), "{json}");
    let back: State = serde_json::from_str(&json).unwrap();
    let bits = |a: &[f64]| a.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&back.x), bits(&state.x), "{json}");
    assert_eq!(bits(&back.v), bits(&state.v), "{json}");
    assert_eq!(back.t.to_bits(), state.t.to_bits());
}
