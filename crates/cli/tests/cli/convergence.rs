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
