//! `timestep run`.
use crate::util::*;

const JSON_FIELDS: [&str; 13] = [
    "scene",
    "method",
    "dt",
    "steps",
    "t_end",
    "diverged",
    "diverged_step",
    "diverged_time",
    "energy_initial",
    "energy_final",
    "energy_max",
    "final_x",
    "final_v",
];

#[test]
fn json_has_the_contract_fields_and_the_known_answer() {
    let j = timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "--dt",
        "0.01",
        "--json",
    ])
    .json();
    for f in JSON_FIELDS {
        assert!(j.get(f).is_some(), "missing {f}: {j}");
    }
    assert_eq!(j["steps"], 1000);
    assert_eq!(j["diverged"], false);
    assert!(j["diverged_step"].is_null() && j["diverged_time"].is_null());
    let x = j["final_x"].as_array().unwrap();
    assert_eq!(x.len(), 6);
    assert!((x[3].as_f64().unwrap() - 10f64.cos()).abs() < 1e-8);
    assert!((j["energy_final"].as_f64().unwrap() - 0.5).abs() < 1e-8);
}

#[test]
fn steps_round_up_and_the_last_step_lands_on_t_end() {
    let j = timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "heun",
        "--dt",
        "0.3",
        "--t-end",
        "1",
        "--json",
    ])
    .json();
    assert_eq!(j["steps"], 4); // ceil(1 / 0.3 - 1e-9)
    let j = timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "heun",
        "--dt",
        "0.1",
        "--t-end",
        "1",
        "--json",
    ])
    .json();
    assert_eq!(j["steps"], 10); // 1 / 0.1 = 10.000000000000002 is not 11 steps
}

#[test]
fn divergence_is_a_result_with_finite_numbers() {
    // Forward Euler on pendulum at 0.05 s: blows up; the run still prints its JSON with
    // finite fields, then exits with status 3 (0 with --allow-divergence).
    let args = [
        "run",
        "--scene",
        "pendulum",
        "--method",
        "forward-euler",
        "--dt",
        "0.05",
    ];
    let json_args = [&args[..], &["--json"]].concat();
    let diverged = timestep(&json_args);
    let out = diverged.exits_diverged();
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    let mut allowed = timestep(&[&json_args[..], &["--allow-divergence"]].concat()).json();
    allowed["seconds"] = j["seconds"].clone();
    assert_eq!(
        allowed, j,
        "--allow-divergence changes the exit status only"
    );
    assert_eq!(j["diverged"], true);
    assert!(j["diverged_step"].as_u64().unwrap() >= 1);
    assert!(j["diverged_time"].as_f64().unwrap() > 0.0);
    for f in ["energy_initial", "energy_final", "energy_max"] {
        assert!(
            j[f].as_f64().is_some(),
            "{f} is not a finite number: {}",
            j[f]
        );
    }
    for v in j["final_x"]
        .as_array()
        .unwrap()
        .iter()
        .chain(j["final_v"].as_array().unwrap())
    {
        assert!(v.as_f64().is_some(), "non-finite in final state");
    }
    let text = timestep(&args).exits_diverged();
    assert!(text.contains("DIVERGED at step"), "{text}");
}

#[test]
fn a_run_that_blows_up_after_its_energy_rose_names_both() {
    // Forward Euler on cloth-8 trips the energy test at step 36 and goes on until the state
    // is non-finite: the line names the energy rise at the diverged step and the step the
    // run stopped after (not "became non-finite" at step 36, where the state was finite).
    let args = [
        "run",
        "--scene",
        "cloth-8",
        "--method",
        "forward-euler",
        "--dt",
        "0.001",
    ];
    let j = timestep(&[&args[..], &["--json", "--allow-divergence"]].concat()).json();
    let (diverged, steps) = (
        j["diverged_step"].as_u64().unwrap(),
        j["steps"].as_u64().unwrap(),
    );
    assert!(diverged < steps && j["non_finite"] == true, "{j}");
    let text = timestep(&args).exits_diverged();
    let line = format!(
        "DIVERGED at step {diverged} (t = {} s): energy rose by more than 10x the scene's energy \
         scale; the state became non-finite after step {steps} (run stopped)",
        j["diverged_time"]
    );
    assert!(text.contains(&line), "{text}");
}

#[test]
fn trajectory_files_in_csv_and_json_lines() {
    let dir = temp_dir("trajectory");
    let csv = dir.join("traj.csv");
    timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "symplectic-euler",
        "--dt",
        "0.1",
        "--t-end",
        "1",
        "--out",
        csv.to_str().unwrap(),
        "--every",
        "3",
    ])
    .ok();
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // Header, steps 0, 3, 6, 9 and the last step 10.
    assert_eq!(lines.len(), 6, "{text}");
    assert!(lines[0].starts_with("step,t,energy,x0_x"));
    assert_eq!(lines[0].split(',').count(), 3 + 12);
    assert!(lines[5].starts_with("10,1,"));
    let jsonl = dir.join("traj.jsonl");
    timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "--dt",
        "0.25",
        "--t-end",
        "1",
        "--out",
        jsonl.to_str().unwrap(),
    ])
    .ok();
    let text = std::fs::read_to_string(&jsonl).unwrap();
    let rows: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 5);
    assert_eq!(rows[4]["t"], 1.0);
    assert_eq!(rows[4]["x"].as_array().unwrap().len(), 6);
    assert!(
        !dir.join("traj.jsonl.tmp").exists(),
        "temporary file left behind"
    );
}

#[test]
fn scene_files_run_like_builtins() {
    let file = scenes_dir().join("pendulum.toml");
    let a = timestep(&[
        "run",
        "--scene",
        file.to_str().unwrap(),
        "--method",
        "backward-euler",
        "--dt",
        "0.05",
        "--json",
    ])
    .json();
    let b = timestep(&[
        "run",
        "--scene",
        "pendulum",
        "--method",
        "backward-euler",
        "--dt",
        "0.05",
        "--json",
    ])
    .json();
    assert_eq!(a["final_x"], b["final_x"]);
    assert_eq!(a["final_v"], b["final_v"]);
}

#[test]
fn implicit_runs_report_newton_work() {
    let j = timestep(&[
        "run",
        "--scene",
        "pendulum",
        "--method",
        "backward-euler",
        "--dt",
        "0.05",
        "--json",
    ])
    .json();
    assert_eq!(j["diverged"], false);
    assert!(j["newton_iterations"].as_u64().unwrap() >= 100); // at least one per step
    assert_eq!(j["rejected_steps"], 0);
}

#[test]
fn bad_numbers_exit_nonzero_naming_the_flag() {
    // The rest of the bad-input catalogue is in errors.rs.
    let base = ["run", "--scene", "oscillator", "--method", "rk4"];
    for (flag, extra) in [
        ("--dt", ["--dt", "-1", "--every", "1"]),
        ("--dt", ["--dt", "nan", "--every", "1"]),
        ("--dt", ["--dt", "inf", "--every", "1"]),
        ("--t-end", ["--dt", "0.1", "--t-end", "-2"]),
    ] {
        let args: Vec<&str> = base.iter().copied().chain(extra).collect();
        timestep(&args).fails_with(&[flag, "must be a positive finite number of seconds"]);
    }
    let args: Vec<&str> = base
        .iter()
        .copied()
        .chain(["--dt", "0.1", "--every", "x"])
        .collect();
    timestep(&args).fails_with(&["--every"]);
    timestep(&base).fails_with(&["--dt is required: scene 'oscillator' gives no default dt"]);
}

#[test]
fn tangent_flag_picks_the_implicit_systems_tangent() {
    let run = |extra: &[&str]| {
        let mut args = vec![
            "run",
            "--scene",
            "cloth-8",
            "--method",
            "backward-euler",
            "--dt",
            "0.02",
            "--json",
        ];
        args.extend_from_slice(extra);
        timestep(&args).json()
    };
    let default = run(&[]);
    let exact = run(&["--tangent", "exact"]);
    assert_eq!(default["tangent"], "symmetric");
    assert_eq!(exact["tangent"], "exact");
    // Both converge to the same steps (the residual is exact either way) ...
    for (a, b) in default["final_x"]
        .as_array()
        .unwrap()
        .iter()
        .zip(exact["final_x"].as_array().unwrap())
    {
        assert!((a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-6);
    }
    // ... but the exact tangent converges in fewer Newton iterations.
    let iterations = |j: &serde_json::Value| j["newton_iterations"].as_u64().unwrap();
    assert!(
        iterations(&exact) < iterations(&default),
        "exact {} vs symmetric {} Newton iterations",
        iterations(&exact),
        iterations(&default)
    );
    let lbe = timestep(&linearized_cloth8_args(None)).json();
    assert_eq!(lbe["tangent"], "definite");
    let rk4 = timestep(&[
        "run", "--scene", "cloth-8", "--method", "rk4", "--dt", "0.001", "--json",
    ])
    .json();
    assert!(rk4["tangent"].is_null());
}

#[test]
fn a_run_that_overflows_stops_at_the_last_finite_state() {
    // Forward Euler on the unit oscillator multiplies x^2 + v^2 by exactly 1 + dt^2 per
    // step, so E_n = 0.5 (1 + dt^2)^n: at dt = 10 the energy overflows f64 at the first
    // n with 0.5 * 101^n > f64::MAX, and the run must stop at the step before it.
    let dt = 10.0f64;
    let last = (1..)
        .take_while(|&n| (0.5 * (1.0 + dt * dt).powi(n)).is_finite())
        .last()
        .unwrap();
    assert_eq!(last, 153); // 101^153 ~ 4.6e306, 101^154 ~ 4.6e308
    let dir = temp_dir("overflow");
    let args = [
        "run",
        "--scene",
        "oscillator",
        "--method",
        "forward-euler",
        "--dt",
        "10",
        "--t-end",
        "10000",
        "--json",
        "--out",
        "traj.csv",
    ];
    let run = timestep_in(&dir, &args);
    // Divergence is a result, not an error: the JSON and the file, then exit status 3.
    let out = run.exits_diverged();
    for word in ["NaN", "nan", "inf", "Infinity"] {
        assert!(!out.contains(word), "{word} in the JSON: {out}");
    }
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["non_finite"], true);
    assert_eq!(j["diverged"], true);
    // The energy test fires first (E_1 = 50.5 J > 0.5 J + 10 * 0.5 J); the overflow stops the run.
    assert_eq!(j["diverged_step"], 1);
    assert_eq!(j["steps"], last);
    assert!(j["failure"].is_null());
    let x = j["final_x"][3].as_f64().unwrap();
    let v = j["final_v"][3].as_f64().unwrap();
    let expected = 0.5 * (1.0 + dt * dt).powi(last);
    let energy = j["energy_final"].as_f64().unwrap();
    assert!(
        ((energy - expected) / expected).abs() < 1e-12,
        "{energy} vs {expected}"
    );
    assert!(((0.5 * (x * x + v * v) - expected) / expected).abs() < 1e-12);
    assert_eq!(j["energy_max"], j["energy_final"]);
    // The trajectory ends at the same last finite state, with no non-finite number.
    let text = std::fs::read_to_string(dir.join("traj.csv")).unwrap();
    let final_row = text.lines().last().unwrap();
    assert!(
        final_row.starts_with(&format!("{last},{},", last as f64 * dt)),
        "{final_row}"
    );
    for cell in final_row.split(',') {
        assert!(cell.parse::<f64>().unwrap().is_finite(), "{final_row}");
    }
}

#[test]
fn linearized_backward_euler_takes_direct_mixed_and_lagged_but_not_full_newton() {
    let run = |choice: Option<&str>| timestep(&linearized_cloth8_args(choice)).json();
    let count = |j: &serde_json::Value, k: &str| j[k].as_u64().unwrap();
    let default = run(None);
    assert!(default["linear_solver"].is_null(), "{default}");
    for choice in ["direct", "mixed", "lagged"] {
        let j = run(Some(choice));
        assert_eq!(j["linear_solver"], choice);
        assert!(count(&j, "refactorizations") <= count(&j, "factorizations"));
        // The same trajectory as the default's f64 factorization (cloth-8 is below the
        // mixed threshold) to the solves' tolerance.
        for (a, b) in j["final_x"]
            .as_array()
            .unwrap()
            .iter()
            .zip(default["final_x"].as_array().unwrap())
        {
            assert!(
                (a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-7,
                "{choice}"
            );
        }
    }
    timestep(&linearized_cloth8_args(Some("full-newton")))
        .fails_with(&["--method", "has no Newton iteration"]);
}

#[test]
fn mixed_precision_reports_its_f64_fallbacks() {
    // cloth-16 folds within half a second: its symmetric tangent turns indefinite, the f32
    // LL^T fails and that factorization is redone in f64 (LDL^T), counted.
    let run = |choice: &str| {
        timestep(&run_args(
            "cloth-16",
            "backward-euler",
            "0.016666666666666666",
            "0.5",
            &["--json", "--linear-solver", choice],
        ))
        .json()
    };
    let count = |j: &serde_json::Value, k: &str| j[k].as_u64().unwrap();
    let (mixed, direct) = (run("mixed"), run("direct"));
    assert!(count(&mixed, "f64_fallbacks") >= 1, "{mixed}");
    assert!(count(&mixed, "f64_fallbacks") <= count(&mixed, "factorizations"));
    assert_eq!(count(&direct, "f64_fallbacks"), 0, "{direct}");
}

#[test]
fn linear_solver_flag_reports_factorizations_refreshes_and_linear_iterations() {
    let run = |choice: &str| {
        timestep(&[
            "run",
            "--scene",
            "cloth-8",
            "--method",
            "backward-euler",
            "--dt",
            "0.02",
            "--json",
            "--linear-solver",
            choice,
        ])
        .json()
    };
    let count = |j: &serde_json::Value, k: &str| j[k].as_u64().unwrap();
    let full = run("full-newton");
    let direct = run("direct");
    let lagged = run("lagged");
    assert_eq!(direct["linear_solver"], "direct");
    assert_eq!(lagged["linear_solver"], "lagged");
    // Full Newton: one factorization and one solve per iteration, nothing to refresh.
    assert_eq!(count(&full, "refactorizations"), 0);
    assert_eq!(
        count(&full, "factorizations"),
        count(&full, "linear_iterations")
    );
    for j in [&direct, &lagged] {
        assert!(
            count(j, "factorizations") < count(&full, "factorizations"),
            "{j}"
        );
        assert!(count(j, "linear_iterations") >= count(j, "newton_iterations"));
        assert!(
            count(j, "refactorizations") > 0,
            "cloth-8 falling refreshes: {j}"
        );
        assert!(count(j, "refactorizations") <= count(j, "factorizations"));
    }
    // The same trajectory to the Newton tolerance.
    for j in [&direct, &lagged] {
        for (a, b) in j["final_x"]
            .as_array()
            .unwrap()
            .iter()
            .zip(full["final_x"].as_array().unwrap())
        {
            assert!((a.as_f64().unwrap() - b.as_f64().unwrap()).abs() < 1e-6);
        }
    }
    let default = timestep(&[
        "run",
        "--scene",
        "cloth-8",
        "--method",
        "backward-euler",
        "--dt",
        "0.02",
        "--json",
    ])
    .json();
    assert_eq!(default["linear_solver"], "direct");
    timestep(&[
        "run",
        "--scene",
        "cloth-8",
        "--method",
        "rk4",
        "--dt",
        "0.001",
        "--linear-solver",
        "lagged",
    ])
    .fails_with(&["--method", "has no Newton iteration"]);
}

#[test]
fn threads_flag_is_reported_and_refused_where_nothing_is_factored() {
    let run = |method: &str, threads: &str| {
        timestep(&run_args(
            "cloth-8",
            method,
            "0.02",
            "0.1",
            &["--json", "--threads", threads],
        ))
    };
    assert_eq!(run("backward-euler", "2").json()["threads"], 2);
    assert_eq!(run("linearized-backward-euler", "3").json()["threads"], 3);
    let default = timestep(&run_args("cloth-8", "bdf2", "0.02", "0.1", &["--json"])).json();
    assert_eq!(default["threads"], 1);
    let explicit = timestep(&run_args("cloth-8", "rk4", "0.001", "0.1", &["--json"])).json();
    assert!(explicit["threads"].is_null(), "{explicit}");
    // The explicit methods and the pairs run their spring kernels in a pool of N threads.
    let pooled = |method: &str| {
        timestep(&run_args(
            "cloth-8",
            method,
            "0.001",
            "0.1",
            &["--json", "--threads", "2"],
        ))
        .json()
    };
    assert_eq!(pooled("rk4")["threads"], 2);
    assert_eq!(pooled("tsit5")["threads"], 2);
    run("projective-dynamics", "2").fails_with(&[
        "--method",
        "has no threaded work",
        "--threads applies to",
    ]);
    run("backward-euler", "0")
        .fails_with(&["error: --threads must be a whole number >= 1, got 0\n"]);
}
