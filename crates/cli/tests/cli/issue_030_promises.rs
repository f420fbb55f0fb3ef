//! Issue 30: promises of docs/methods.md and docs/errors.md that no test could fail before.
use crate::util::timestep;
use serde_json::Value;

const FRAME: &str = "0.016666666666666666";

fn dt_limit(method: &str) -> Value {
    let list = timestep(&[
        "dt-limit", "--scene", "cloth-16", "--method", method, "--json",
    ])
    .json();
    assert_eq!(list.as_array().map(Vec::len), Some(1), "{list}");
    list[0].clone()
}

/// docs/methods.md, XPBD "Failure mode": on cloth-16 the energy test trips at one substep per
/// 1/60 s frame while the state stays finite, the measured limit is 1.88e-3 s (about 9
/// substeps a frame), and linear theory predicts none.
#[test]
fn xpbd_on_cloth_16_fails_the_energy_test_at_one_substep_a_frame() {
    let run = timestep(&[
        "run", "--scene", "cloth-16", "--method", "xpbd", "--dt", FRAME, "--json",
    ]);
    let j: Value = serde_json::from_str(&run.exits_diverged()).unwrap();
    assert_eq!(
        (&j["diverged"], &j["non_finite"], &j["failure"]),
        (&true.into(), &false.into(), &Value::Null),
        "the energy test, not a blow-up or a failed step"
    );
    // The rise above 10x the energy scale that the test checks, before the end.
    let (scale, max) = (j["energy_scale"].as_f64(), j["energy_max"].as_f64());
    assert!(max.unwrap() > 10.0 * scale.unwrap(), "{scale:?} {max:?}");
    assert!(j["diverged_step"].as_u64().unwrap() < 60);
    let limit = dt_limit("xpbd");
    assert_eq!(limit["dt_predicted"], "inf", "{limit}");
    let measured = limit["dt_measured"].as_f64().unwrap();
    assert!((measured / 1.54e-3 - 1.0).abs() < 0.005, "{limit}");
    assert_eq!((1.0 / 60.0 / measured).ceil(), 11.0, "{limit}");
}

/// docs/methods.md and docs/advice.md: projective dynamics has no dt limit on cloth-16, predicted
/// or measured (one classification run at the largest dt searched).
#[test]
fn projective_dynamics_has_no_dt_limit_on_cloth_16() {
    let limit = dt_limit("projective-dynamics");
    assert_eq!(
        (&limit["dt_predicted"], &limit["dt_measured"]),
        (&"inf".into(), &"inf".into()),
        "{limit}"
    );
    assert_eq!(limit["runs"], 1, "{limit}");
}

/// docs/errors.md, row 23: the near miss `rk5` is refused with "did you mean rk4?".
#[test]
fn rk5_is_refused_with_did_you_mean_rk4() {
    timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk5",
        "--dt",
        "0.1",
    ])
    .fails_with(&["--method: unknown method 'rk5'", "; did you mean rk4?"]);
}
