//! Issue 22, "The command line": fractions for times, `--fps`/`--substeps`, forgiving method
//! names, the exit status of a diverged run, `convergence`'s range check, times as n dt,
//! readable energies, the progress line.
use crate::util::*;

/// `run --json` without its wall-clock fields.
fn result_without_wall_time(args: &[&str]) -> serde_json::Value {
    let mut json = timestep(args).json();
    json.as_object_mut().unwrap().remove("seconds");
    json
}

#[test]
fn a_fraction_is_the_same_bits_as_its_decimal() {
    let fraction =
        result_without_wall_time(&run_args("pendulum", "rk4", "1/60", "1/2", &["--json"]));
    let decimal = result_without_wall_time(&run_args(
        "pendulum",
        "rk4",
        "0.016666666666666666",
        "0.5",
        &["--json"],
    ));
    assert_eq!(
        fraction["dt"].as_f64().unwrap().to_bits(),
        (1.0f64 / 60.0).to_bits()
    );
    assert_eq!(fraction, decimal);
}

#[test]
fn a_bad_fraction_is_refused_naming_the_flag() {
    for (flag, value) in [
        ("--dt", "1/0"),
        ("--dt", "-1/60"),
        ("--t-end", "1/2/3"),
        ("--t-end", "a/b"),
    ] {
        let mut args = vec!["run", "--scene", "oscillator", "--method", "rk4"];
        args.extend([flag, value]);
        if flag == "--t-end" {
            args.extend(["--dt", "0.1"]);
        }
        timestep(&args).fails_with(&[&format!("{flag}: {value} is not a number of seconds")]);
    }
    timestep(&["advise", "--scene", "oscillator", "--frame", "1/0"])
        .fails_with(&["--frame: 1/0 is not a number of seconds"]);
    timestep(&["work-precision", "--scene", "oscillator", "--t-end", "0/1"])
        .fails_with(&["--t-end: 0/1 is not a number of seconds"]);
}

#[test]
fn method_names_ignore_case_and_take_underscores() {
    let canonical = result_without_wall_time(&run_args(
        "pendulum",
        "backward-euler",
        "0.01",
        "0.2",
        &["--json"],
    ));
    let typed = result_without_wall_time(&run_args(
        "pendulum",
        "Backward_Euler",
        "0.01",
        "0.2",
        &["--json"],
    ));
    assert_eq!(typed["method"], "backward-euler");
    assert_eq!(typed, canonical);
    let rk4 = timestep(&[
        "convergence",
        "--scene",
        "oscillator",
        "--method",
        "RK4",
        "--json",
    ])
    .json();
    assert_eq!(rk4["method"], "rk4");
}

#[test]
fn a_near_miss_is_refused_with_the_name_it_was_meant_to_be() {
    let err = timestep(&run_args("oscillator", "dopri", "0.1", "1", &[])).fails_with(&[
        "--method: unknown method 'dopri'; valid methods: ",
        "; did you mean dopri5?",
    ]);
    assert!(err.contains("forward-euler"), "{err}");
    timestep(&[
        "dt-limit",
        "--scene",
        "oscillator",
        "--method",
        "backward-eular",
    ])
    .fails_with(&[
        "--method (or `all`): unknown method 'backward-eular'",
        "did you mean backward-euler?",
    ]);
    timestep(&[
        "work-precision",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "huen",
    ])
    .fails_with(&["unknown method 'huen'", "did you mean heun?"]);
}

#[test]
fn a_diverged_run_exits_3_after_its_json_and_its_file() {
    let dir = temp_dir("issue-022-diverged");
    // Heun on the pendulum at 0.05 s diverges at step 4 (energy growth).
    let args = run_args(
        "pendulum",
        "heun",
        "0.05",
        "1",
        &["--json", "--out", "traj.csv"],
    );
    let out = timestep_in(&dir, &args).exits_diverged();
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["diverged"], true);
    let rows = std::fs::read_to_string(dir.join("traj.csv")).unwrap();
    assert!(
        rows.lines().count() > 1,
        "the trajectory was written: {rows}"
    );
    let allowed = [&args[..], &["--allow-divergence"]].concat();
    assert!(timestep_in(&dir, &allowed)
        .ok()
        .contains("\"diverged\":true"));
    // An error-controlled run stopped by --max-steps is a diverged run too.
    let pair = [
        "run",
        "--scene",
        "chain-16",
        "--method",
        "bs3",
        "--t-end",
        "1",
        "--max-steps",
        "10",
    ];
    let summary = timestep(&pair).exits_diverged();
    assert!(
        summary.contains("DIVERGED at step 9") && summary.contains("(max_steps)"),
        "{summary}"
    );
    // A run that does not diverge exits 0 whatever the flag.
    timestep(&run_args("pendulum", "rk4", "0.01", "0.1", &[])).ok();
}
