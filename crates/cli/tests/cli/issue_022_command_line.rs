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
fn advise_takes_its_frame_as_a_fraction() {
    let j = timestep(&[
        "advise",
        "--scene",
        "oscillator",
        "--frame",
        "1/24",
        "--json",
    ])
    .json();
    assert_eq!(
        j["frame"].as_f64().unwrap().to_bits(),
        (1.0f64 / 24.0).to_bits()
    );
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

#[test]
fn fps_and_substeps_give_dt_and_write_once_per_frame() {
    let dir = temp_dir("issue-022-fps");
    let by_fps = [
        "run",
        "--scene",
        "pendulum",
        "--method",
        "rk4",
        "--t-end",
        "1",
        "--fps",
        "60",
        "--substeps",
        "4",
        "--out",
        "fps.csv",
        "--json",
    ];
    let j = timestep_in(&dir, &by_fps).json();
    assert_eq!(
        j["dt"].as_f64().unwrap().to_bits(),
        (1.0f64 / 240.0).to_bits()
    );
    assert_eq!(j["steps"], 240);
    let by_dt = run_args(
        "pendulum",
        "rk4",
        "1/240",
        "1",
        &["--every", "4", "--out", "dt.csv"],
    );
    timestep_in(&dir, &by_dt).ok();
    let fps = std::fs::read_to_string(dir.join("fps.csv")).unwrap();
    assert_eq!(fps, std::fs::read_to_string(dir.join("dt.csv")).unwrap());
    // The initial state and one state per frame: steps 0, 4, ..., 240.
    let steps: Vec<usize> = fps
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(steps, (0..=60).map(|j| 4 * j).collect::<Vec<_>>());
    // --fps alone is one step per frame, the same bits as --dt 1/60.
    let alone = timestep(&[
        "run", "--scene", "pendulum", "--method", "rk4", "--t-end", "1", "--fps", "60", "--json",
    ])
    .json();
    assert_eq!(
        alone["dt"].as_f64().unwrap().to_bits(),
        (1.0f64 / 60.0).to_bits()
    );
}

#[test]
fn fps_refuses_dt_every_and_bad_values() {
    let base = ["run", "--scene", "pendulum", "--method", "rk4"];
    let with = |extra: &[&'static str]| [&base[..], extra].concat();
    timestep(&with(&["--fps", "60", "--dt", "0.01"])).fails_with(&[
        "--fps",
        "--dt",
        "cannot be used with",
    ]);
    timestep(&with(&["--fps", "60", "--every", "2"])).fails_with(&[
        "--fps",
        "--every",
        "cannot be used with",
    ]);
    timestep(&with(&["--dt", "0.01", "--substeps", "2"])).fails_with(&["--substeps 2 needs --fps"]);
    timestep(&with(&["--fps", "60", "--substeps", "0"]))
        .fails_with(&["--substeps must be a whole number >= 1, got 0"]);
    timestep(&with(&["--fps", "0"]))
        .fails_with(&["--fps must be a positive finite number of frames per second, got 0"]);
    timestep(&with(&["--fps", "1/0"]))
        .fails_with(&["--fps: 1/0 is not a number of frames per second"]);
}

#[test]
fn times_are_step_numbers_times_dt_not_sums() {
    let dir = temp_dir("issue-022-times");
    // 20 steps of 0.05 s: summed, step 19 would be at 0.9500000000000002 s.
    let args = run_args("oscillator", "rk4", "0.05", "1", &["--out", "traj.csv"]);
    timestep_in(&dir, &args).ok();
    let csv = std::fs::read_to_string(dir.join("traj.csv")).unwrap();
    let times: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(times[19], "0.95", "{csv}");
    assert_eq!(times[7], "0.35");
    assert_eq!(times[20], "1");
    let jsonl = run_args("oscillator", "rk4", "1/60", "1", &["--out", "traj.jsonl"]);
    timestep_in(&dir, &jsonl).ok();
    let line = std::fs::read_to_string(dir.join("traj.jsonl")).unwrap();
    let t57: serde_json::Value = serde_json::from_str(line.lines().nth(57).unwrap()).unwrap();
    assert_eq!(t57["t"].as_f64().unwrap(), 0.95);
    // Forward Euler on cloth-8 at 1 ms goes non-finite at step 36: at 0.036 s, not 0.036000000000000025 s.
    let diverged = timestep(&run_args("cloth-8", "forward-euler", "0.001", "1", &[]));
    let summary = diverged.exits_diverged();
    assert!(
        summary.contains("DIVERGED at step 36 (t = 0.036 s)"),
        "{summary}"
    );
    let j = timestep(&run_args(
        "cloth-8",
        "forward-euler",
        "0.001",
        "1",
        &["--json", "--allow-divergence"],
    ))
    .json();
    assert_eq!(j["diverged_time"].as_f64().unwrap(), 0.036);
}

#[test]
fn energies_in_the_summary_read_as_numbers() {
    let oscillator = timestep(&run_args(
        "oscillator",
        "symplectic-euler",
        "0.05",
        "1",
        &[],
    ))
    .ok();
    assert!(
        oscillator.contains("energy: initial 0.5 J  final 0.4891 J  max 0.5 J")
            && oscillator.contains("damping took 0 J, the integrator changed -0.01093 J"),
        "{oscillator}"
    );
    // cloth-8 starts at rest: its initial energy is round-off (1.464e-27 J against 13.4 J).
    let cloth = timestep(&run_args("cloth-8", "backward-euler", "0.01", "0.1", &[])).ok();
    assert!(cloth.contains("energy: initial 0 J  final -"), "{cloth}");
    for text in [&oscillator, &cloth] {
        assert!(!text.contains("e0 J") && !text.contains("e-27"), "{text}");
    }
}

/// A run of a few hundred steps: with the progress line due at once
/// (`TIMESTEP_PROGRESS_AFTER_MS=0`) it would draw it; no test depends on the machine's speed.
const SHORT_RUN: [&str; 9] = [
    "run", "--scene", "cloth-8", "--method", "rk4", "--dt", "0.001", "--t-end", "0.5",
];

#[test]
fn no_progress_line_when_stderr_is_not_a_terminal() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_timestep"))
        .args(SHORT_RUN)
        .env("TIMESTEP_PROGRESS_AFTER_MS", "0")
        .output()
        .expect("run timestep");
    assert!(out.status.success(), "{out:?}");
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "",
        "stderr is a pipe here"
    );
}

#[test]
fn a_progress_line_on_a_terminal_once_due() {
    // `script` runs the command on a pseudo-terminal and copies what it prints.
    let bin = env!("CARGO_BIN_EXE_timestep");
    let on_terminal = |after_ms: &str| {
        let command = format!("{bin} {}", SHORT_RUN.join(" "));
        let out = std::process::Command::new("script")
            .args(["-qec", &command, "/dev/null"])
            .env("TIMESTEP_PROGRESS_AFTER_MS", after_ms)
            .output()
            .expect("`script` (util-linux) runs a command on a pseudo-terminal");
        assert!(out.status.success(), "{command}: {out:?}");
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let due = on_terminal("0");
    assert!(due.contains("\r\x1b[Ktimestep run: t = "), "{due}");
    assert!(due.contains("s of 0.5 s ("), "{due}");
    // Due after an hour: a run of well under that shows no line.
    let not_due = on_terminal("3600000");
    assert!(
        !not_due.contains("timestep run: t = "),
        "a run shorter than the delay shows no line: {not_due}"
    );
}
