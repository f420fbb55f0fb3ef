//! `timestep run` with the embedded pairs (bs3, dopri5, tsit5): error control, frames at exact
//! times by dense output, the five summary fields, the stiffness message, bad tolerances.
use crate::util::*;

#[test]
fn a_pair_runs_under_error_control_and_reports_its_steps() {
    for method in ["bs3", "dopri5", "tsit5"] {
        let j = timestep(&[
            "run",
            "--scene",
            "oscillator",
            "--method",
            method,
            "--rtol",
            "1e-6",
            "--atol",
            "1e-9",
            "--json",
        ])
        .json();
        let accepted = j["accepted_steps"].as_u64().unwrap();
        assert_eq!(j["steps"], accepted, "{method}");
        assert!(accepted > 10 && accepted < 2000, "{method}: {j}");
        assert!(j["rejected_steps"].as_u64().is_some());
        let (lo, hi) = (j["dt_min"].as_f64().unwrap(), j["dt_max"].as_f64().unwrap());
        assert!(0.0 < lo && lo < hi, "{method}: dt {lo} ... {hi}");
        assert_eq!(j["stiffness_detected"], false, "{method}");
        assert_eq!(j["rtol"], 1e-6);
        assert_eq!(j["atol"], 1e-9);
        assert_eq!(j["t_end"], 10.0);
        // x1(10) = cos 10: within a small multiple of the tolerance (global error ~ tol).
        let x = j["final_x"][3].as_f64().unwrap();
        assert!((x - 10f64.cos()).abs() < 1e-4, "{method}: x1 = {x}");
    }
    // A fixed-step run reports the same fields: every step accepted, at dt.
    let j = timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "--dt",
        "0.1",
        "--json",
    ])
    .json();
    assert_eq!(j["accepted_steps"], 100);
    assert_eq!(j["dt_min"], 0.1);
    assert_eq!(j["dt_max"], 0.1);
    assert_eq!(j["stiffness_detected"], false);
    assert!(j["rtol"].is_null());
}

#[test]
fn frames_are_written_at_exact_times_by_dense_output() {
    let dir = temp_dir("adaptive-frames");
    let out = dir.join("traj.csv");
    let j = timestep_in(
        &dir,
        &[
            "run",
            "--scene",
            "oscillator",
            "--method",
            "dopri5",
            "--rtol",
            "1e-8",
            "--atol",
            "1e-8",
            "--dt",
            "0.05",
            "--every",
            "2",
            "--out",
            "traj.csv",
            "--json",
        ],
    )
    .json();
    // Frames every 0.1 s, while the steps are far longer than that.
    assert!(j["accepted_steps"].as_u64().unwrap() < 100, "{j}");
    let text = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| l.chars().next().is_some_and(|c| c.is_ascii_digit()))
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 101, "{text}");
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], i as f64, "frame index");
        let t = (i as f64 * 0.1).min(10.0);
        assert_eq!(r[1], t, "frame {i} time");
        // column 2 energy, then x (p0 then p1)
        assert!(
            (r[6] - t.cos()).abs() < 1e-6,
            "frame {i}: x1 {} vs {}",
            r[6],
            t.cos()
        );
    }
}

#[test]
fn stiffness_is_said_once_with_a_suggestion() {
    let j = timestep(&[
        "run", "--scene", "chain-16", "--method", "dopri5", "--rtol", "1e-3", "--json",
    ])
    .json();
    assert_eq!(j["stiffness_detected"], true, "{j}");
    let msg = j["stiffness"].as_str().unwrap();
    for needle in [
        "stiffness detected at t = ",
        "rad/s",
        "timestep-stability predicts dopri5 stable below dt = ",
        "linearized-backward-euler",
    ] {
        assert!(msg.contains(needle), "{needle} not in {msg}");
    }
    let text = timestep(&[
        "run", "--scene", "chain-16", "--method", "dopri5", "--rtol", "1e-3",
    ])
    .ok();
    assert_eq!(text.matches("stiffness detected").count(), 1, "{text}");
}

#[test]
fn bad_tolerances_are_clear_errors() {
    let cases: &[(&[&str], &str)] = &[
        (&["--method", "dopri5", "--rtol", "0"], "error: --rtol: rtol must be a finite number > 0, got 0"),
        (&["--method", "dopri5", "--rtol", "-0.5"], "error: --rtol: rtol must be a finite number > 0, got -0.5"),
        (&["--method", "tsit5", "--rtol", "NaN"], "error: --rtol: rtol must be a finite number > 0, got NaN"),
        (&["--method", "tsit5", "--atol", "-1"], "error: --atol: atol must be a finite number >= 0, got -1"),
        (&["--method", "bs3", "--atol", "nan"], "error: --atol: atol must be a finite number >= 0, got NaN"),
        (&["--method", "rk4", "--dt", "0.1", "--rtol", "1e-6"], "error: --rtol: method 'rk4' has no error estimate: tolerances apply to the embedded pairs only (bs3, dopri5, tsit5)"),
        (&["--method", "backward-euler", "--dt", "0.1", "--atol", "1e-6"], "error: --atol: method 'backward-euler' has no error estimate"),
        (&["--method", "dopri5", "--dt", "0"], "error: --dt must be a positive finite number of seconds, got 0"),
        (&["--method", "dopri5", "--tangent", "exact"], "error: --method: method 'dopri5' is explicit: a tangent applies to the implicit methods only"),
    ];
    for (extra, message) in cases {
        let mut args = vec!["run", "--scene", "oscillator"];
        args.extend_from_slice(extra);
        timestep(&args).fails_with(&[message]);
    }
}

#[test]
fn convergence_and_stability_take_the_pairs_at_a_fixed_step() {
    let j = timestep(&[
        "convergence",
        "--scene",
        "oscillator",
        "--method",
        "bs3",
        "--json",
    ])
    .json();
    let p = j["observed_order"].as_f64().unwrap();
    assert!((p - 3.0).abs() < 0.1, "bs3 observed order {p}");
    // DOPRI5's stability function: real-axis limit 3.3066 (HW II, IV.2, Fig. 2.1).
    let j = timestep(&["stability", "--method", "dopri5", "--json"]).json();
    let real = j[0]["real_limit"].as_f64().unwrap();
    assert!(
        (real.abs() - 3.3066).abs() < 1e-3,
        "dopri5 real-axis limit {real}"
    );
}
