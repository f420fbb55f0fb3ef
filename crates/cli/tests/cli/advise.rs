//! `timestep advise` (issue 13): the ranked table, the recommendation line, every candidate
//! in the JSON, and its bad input.
use crate::util::timestep;
use serde_json::Value;

/// Every method of `timestep methods --json`, the adaptive pairs included (issue 22: the
/// advice steps them at a fixed number of substeps per frame like the others).
pub(crate) fn method_names() -> Vec<String> {
    let list = timestep(&["methods", "--json"]).json();
    list.as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap().to_string())
        .collect()
}

#[test]
fn advise_json_gives_every_candidate_with_its_fields() {
    let frame = 0.05;
    let args = [
        "advise",
        "--scene",
        "oscillator",
        "--frame",
        "0.05",
        "--tolerance",
        "1e-6",
        "--json",
    ];
    let out: Value = timestep(&args).json();
    let list = out["candidates"].as_array().unwrap();
    let mut names: Vec<String> = list
        .iter()
        .map(|c| c["method"].as_str().unwrap().to_string())
        .collect();
    names.sort();
    let mut expected = method_names();
    expected.sort();
    assert_eq!(names, expected);
    for (i, c) in list.iter().enumerate() {
        for k in [
            "method",
            "substeps",
            "dt",
            "stable_dt",
            "step_seconds",
            "cost_per_simulated_second",
            "rank",
            "verdict",
            "why",
            "error",
            "measured_dt",
            "limit_source",
            "cost_noise",
            "measured_error",
            "energy_numerical_j",
            "energy_damping_j",
        ] {
            assert!(c.get(k).is_some(), "{k} missing in {c}");
        }
        assert_eq!(c["rank"].as_u64().unwrap(), i as u64 + 1, "{c}");
        let substeps = c["substeps"].as_f64().unwrap();
        let dt = c["dt"].as_f64().unwrap();
        assert!((dt * substeps / frame - 1.0).abs() < 1e-12, "{c}");
        if let (Some(step), Some(cost)) = (
            c["step_seconds"].as_f64(),
            c["cost_per_simulated_second"].as_f64(),
        ) {
            // Steps per simulated second: substeps / frame = 1 / dt.
            assert!((cost * dt / step - 1.0).abs() < 1e-12, "{c}");
        }
        assert!(!c["why"].as_str().unwrap().is_empty(), "{c}");
    }
    // A tight tolerance: an explicit method of order 4 or 5 wins (rk4 on a quiet machine,
    // 1.5x cheaper than dopri5 and tsit5; which of the three is a matter of timing, so the
    // test does not name it), its measured error within the tolerance.
    let best = &list[0];
    assert_eq!(out["recommendation"], best["method"]);
    assert_eq!(best["verdict"], "recommended");
    assert_eq!(best["kind"].as_str(), Some("explicit"), "{best}");
    assert!(best["order"].as_u64().unwrap() >= 4, "{best}");
    assert!(best["error"].as_f64().unwrap() <= 1e-6, "{best}");
    let rk4 = list.iter().find(|c| c["method"] == "rk4").unwrap();
    assert_eq!(
        rk4["stable_dt"]
            .as_f64()
            .map(|v| (v - 8f64.sqrt()).abs() < 1e-6),
        Some(true)
    );
    // Forward Euler, Heun and midpoint grow the undamped mode at every dt.
    for m in ["forward-euler", "heun", "midpoint"] {
        let c = list.iter().find(|c| c["method"] == m).unwrap();
        assert_eq!(
            (c["verdict"].as_str(), &c["stable_dt"]),
            (Some("unstable"), &Value::from(0))
        );
    }
    let be = list
        .iter()
        .find(|c| c["method"] == "backward-euler")
        .unwrap();
    assert_eq!(be["stable_dt"], "inf");
    // Issue 22: every usable candidate was run against the reference at the stated horizon,
    // its error within the tolerance; the implicit methods' limits were measured.
    assert_eq!(out["accuracy_t_end"], 10.0);
    for c in list.iter().filter(|c| {
        ["recommended", "tie", "costlier", "too-many-substeps"]
            .contains(&c["verdict"].as_str().unwrap())
    }) {
        let error = c["measured_error"]
            .as_f64()
            .unwrap_or_else(|| panic!("{c}"));
        assert!(error <= 1e-6 && c["error"] == c["measured_error"], "{c}");
        assert!(c["energy_numerical_j"].is_number(), "{c}");
        if c["kind"] == "implicit" {
            assert_eq!(c["limit_source"], "measured", "{c}");
        }
    }
    // `tie`: null, or the tied names with the recommendation first.
    match out["tie"].as_array() {
        Some(tie) => assert_eq!(tie[0], out["recommendation"], "{out}"),
        None => assert!(out.get("tie").is_some_and(Value::is_null), "{out}"),
    }
}

#[test]
fn advise_json_without_a_tolerance_checks_the_default_one() {
    // Issue 28: accuracy always. The damped oscillator's particles start at the origin and
    // at (1, 0, 0): its bounding-box diagonal is 1 m, the default tolerance 1e-2 m.
    let out: Value = timestep(&["advise", "--scene", "damped-oscillator", "--json"]).json();
    assert_eq!(
        (&out["tolerance"], &out["tolerance_source"]),
        (&Value::from(0.01), &Value::from("default")),
        "{out}"
    );
    assert!(out["reference"].is_string(), "{out}");
    for c in out["candidates"].as_array().unwrap() {
        assert!(c.get("error").is_some(), "{c}");
        if c["cost_per_simulated_second"].is_number() && c["verdict"] != "unstable" {
            assert!(c["measured_error"].is_number(), "{c}");
        }
    }
    assert_eq!(out["candidates"][0]["confirmed"], true);
    assert_eq!(out["recommendation"], out["candidates"][0]["method"]);
    // A tie names the recommendation and the rank-2 candidate, whose verdict says so.
    if let Some(tie) = out["tie"].as_array() {
        assert_eq!(tie[0], out["recommendation"], "{out}");
        assert!(tie.len() >= 2, "{out}");
        for (i, name) in tie.iter().enumerate().skip(1) {
            let c = &out["candidates"][i];
            assert_eq!(
                (name, &c["verdict"]),
                (&c["method"], &"tie".into()),
                "{out}"
            );
        }
    } else {
        assert!(out["tie"].is_null(), "{out}");
        assert!(out["candidates"]
            .as_array()
            .unwrap()
            .iter()
            .all(|c| c["verdict"] != "tie"));
    }
    let best = &out["candidates"][0];
    assert!(best["energy_numerical_j"].is_number() && best["energy_damping_j"].is_number());
}

#[test]
fn advise_prints_a_ranked_table_and_one_recommendation_line() {
    let out = timestep(&["advise", "--scene", "damped-oscillator"]).ok();
    let lines: Vec<&str> = out.lines().collect();
    let last = lines.last().unwrap();
    assert!(
        last.starts_with("recommendation: ") && out.matches("recommendation: ").count() == 1,
        "{out}"
    );
    let header = lines
        .iter()
        .position(|l| l.starts_with("rank method"))
        .unwrap();
    let rows = &lines[header + 1..lines.len() - 1];
    assert_eq!(rows.len(), method_names().len(), "{out}");
    for (i, row) in rows.iter().enumerate() {
        assert!(
            row.trim_start().starts_with(&format!("{} ", i + 1)),
            "{row}"
        );
    }
    // The recommended method is the one of rank 1, named in the line.
    let first = rows[0].split_whitespace().nth(1).unwrap();
    assert!(rows[0].contains("recommended: "), "{out}");
    // A tie (issue 22) names every tied candidate, the recommended one first, then
    // recommends it.
    let tied: Vec<&str> = rows
        .iter()
        .filter(|r| r.contains(" tie: "))
        .map(|r| r.split_whitespace().nth(1).unwrap())
        .collect();
    if !tied.is_empty() {
        let (names, _) = last.split_once(" (within").unwrap_or(("", ""));
        assert!(
            names.starts_with(&format!("recommendation: tie between {first}")),
            "{out}"
        );
        for name in &tied {
            assert!(names.contains(name), "{name} not named: {out}");
        }
        assert!(last.contains(&format!("): {first} (")), "{out}");
    } else {
        assert!(
            last.starts_with(&format!("recommendation: {first} (")),
            "{out}"
        );
    }
}

#[test]
fn advise_bad_input_is_one_line_and_exit_2() {
    for (flag, value, message) in [
        (
            "--frame",
            "0",
            "error: --frame must be a finite number > 0 s, got 0",
        ),
        (
            "--frame",
            "-0.01",
            "error: --frame must be a finite number > 0 s, got -0.01",
        ),
        (
            "--frame",
            "nan",
            "error: --frame must be a finite number > 0 s, got NaN",
        ),
        (
            "--frame",
            "inf",
            "error: --frame must be a finite number > 0 s, got inf",
        ),
        (
            "--tolerance",
            "0",
            "error: --tolerance must be a finite number > 0 m, got 0",
        ),
        (
            "--tolerance",
            "-0.5",
            "error: --tolerance must be a finite number > 0 m, got -0.5",
        ),
        (
            "--tolerance",
            "NaN",
            "error: --tolerance must be a finite number > 0 m, got NaN",
        ),
        (
            "--frame",
            "fast",
            "error: invalid value 'fast' for '--frame <FRAME>'",
        ),
    ] {
        timestep(&["advise", "--scene", "oscillator", flag, value]).fails_with(&[message]);
    }
    // Negative values in scientific notation reach the check (clap's own negative-number test
    // does not know exponents: numeric flags take hyphen values), with or without `=`.
    for args in [["--tolerance", "-1e-3"], ["--tolerance=-1e-3", "--json"]] {
        timestep(&["advise", "--scene", "oscillator", args[0], args[1]])
            .fails_with(&["error: --tolerance must be a finite number > 0 m, got -0.001"]);
    }
    timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "--dt",
        "-1e-3",
    ])
    .fails_with(&["error: --dt must be a positive finite number of seconds, got -0.001"]);
    timestep(&["advise", "--scene", "no-such-scene"]).fails_with(&["error: --scene no-such-scene"]);
}

#[test]
fn a_tolerance_finer_than_the_reference_resolves_is_refused_with_the_resolution() {
    // Issue 28: the oscillator's rk4 reference ends its 8 halvings on round-off near 1e-15 m
    // over 10 s, above a tenth of 1e-15 m: refused, naming the finest tolerance it
    // resolves, instead of ranking against a reference coarser than the tolerance.
    let err = timestep(&["advise", "--scene", "oscillator", "--tolerance", "1e-15"]).fails_with(&[
        "error: tolerance 1e-15 m is finer than the reference resolves: rk4 at dt",
        "it resolves tolerances down to ",
        "give a --tolerance of at least that",
    ]);
    let resolution: f64 = err
        .split("down to ")
        .nth(1)
        .and_then(|r| r.split(" m").next())
        .and_then(|r| r.parse().ok())
        .unwrap_or_else(|| panic!("no resolution in {err}"));
    assert!(resolution > 1e-15 && resolution < 1e-3, "{err}");
}
