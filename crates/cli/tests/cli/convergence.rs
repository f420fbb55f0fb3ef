//! `timestep convergence`.
use crate::util::*;

#[test]
fn observed_orders_on_the_oscillator() {
    for (method, order) in [
        ("forward-euler", 1.0),
        ("velocity-verlet", 2.0),
        ("rk4", 4.0),
        ("bdf2", 2.0),
    ] {
        let j = timestep(&[
            "convergence",
            "--scene",
            "oscillator",
            "--method",
            method,
            "--json",
        ])
        .json();
        assert_eq!(j["method"], method);
        assert_eq!(j["orders"].as_array().unwrap().len(), 4);
        let p = j["observed_order"].as_f64().unwrap();
        assert!((p - order).abs() < 0.1, "{method}: {p}");
    }
}

#[test]
fn damped_oscillator_against_its_closed_form() {
    let j = timestep(&[
        "convergence",
        "--scene",
        "damped-oscillator",
        "--method",
        "midpoint",
        "--json",
    ])
    .json();
    let p = j["observed_order"].as_f64().unwrap();
    assert!((p - 2.0).abs() < 0.1, "{p}");
}

#[test]
fn scenes_without_an_answer_use_a_reference_run() {
    let j = timestep(&[
        "convergence",
        "--scene",
        "pendulum",
        "--method",
        "rk4",
        "--json",
    ])
    .json();
    assert!(j["reference"].as_str().unwrap().contains("rk4"));
    // RK4 is unstable on the stiff pendulum at the coarse steps: those points are null.
    assert!(j["errors"][0].is_null());
}

/// `convergence --json` of `method` on `scene` with `extra` flags.
fn sweep(scene: &str, method: &str, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "convergence",
        "--scene",
        scene,
        "--method",
        method,
        "--json",
    ];
    args.extend_from_slice(extra);
    timestep(&args).json()
}

#[test]
fn issue_022_points_outside_the_asymptotic_range_are_named() {
    // The default sweep of RK4 on the oscillator: orders 3.94 ... 3.99, far above round-off.
    let clean = sweep("oscillator", "rk4", &[]);
    assert_eq!(clean["asymptotic"], true, "{clean}");
    assert_eq!(clean["asymptotic_notes"].as_array().unwrap().len(), 0);
    // On the pendulum the stable points give 3.16 then 3.75: they disagree by more than 0.3.
    let pendulum = sweep("pendulum", "rk4", &[]);
    assert_eq!(pendulum["asymptotic"], false);
    let notes = pendulum["asymptotic_notes"].to_string();
    assert!(
        notes.contains("spread from 3.158 to 3.754, more than 0.3"),
        "{notes}"
    );
    // RK4 against the exact answer is down to round-off by 2^-12 s.
    let fine = sweep(
        "oscillator",
        "rk4",
        &["--dt-max", "1/64", "--halvings", "6"],
    );
    assert_eq!(fine["asymptotic"], false);
    let notes = fine["asymptotic_notes"].to_string();
    assert!(
        notes.contains("within 100x of the reference's own check"),
        "{notes}"
    );
    let table = timestep(&["convergence", "--scene", "pendulum", "--method", "rk4"]).ok();
    assert!(
        table.contains("not in the asymptotic range: the pairwise orders spread"),
        "{table}"
    );
}

#[test]
fn issue_022_the_sweep_takes_a_dt_range() {
    let default = sweep("damped-oscillator", "heun", &[]);
    let part = sweep(
        "damped-oscillator",
        "heun",
        &["--dt-max", "0.03125", "--halvings", "3"],
    );
    let dts: Vec<f64> = part["dts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_f64().unwrap())
        .collect();
    assert_eq!(dts, [0.03125, 0.015625, 0.0078125, 0.00390625]);
    // The same steps give the same errors, bit for bit, whichever sweep they are in.
    assert_eq!(
        part["errors"].as_array().unwrap()[..],
        default["errors"].as_array().unwrap()[1..]
    );
    assert_eq!(part["orders"].as_array().unwrap().len(), 3);
    let base = ["convergence", "--scene", "oscillator", "--method", "rk4"];
    timestep(&[&base[..], &["--halvings", "0"]].concat())
        .fails_with(&["--halvings must be a whole number >= 1, got 0"]);
    timestep(&[&base[..], &["--dt-max", "0"]].concat())
        .fails_with(&["--dt-max must be a positive finite number of seconds, got 0"]);
}
