//! Same input, same bits: stdout (JSON and text) and `--out` trajectory files are
//! byte-identical across runs and rayon thread counts, once the wall-clock values (JSON
//! fields `seconds` / `*_seconds`, the text summary's `wall time`) are cut out textually.
use crate::util::*;
use std::process::Command;

/// Thread counts the doc promises (docs/reliability.md, "Determinism"), each after a first
/// run at 1 thread (so 1 twice).
const THREADS: [&str; 3] = ["1", "2", "4"];

/// Cut the value after every `"seconds":` / `"..._seconds":` key and after `wall time `
/// in the text summary, keeping every other byte (key order, spacing, digits) as printed.
pub fn strip_wall_clock(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    loop {
        let json_key = rest.find("seconds\":").map(|i| i + "seconds\":".len());
        let text_key = rest.find("wall time ").map(|i| i + "wall time ".len());
        let cut = match (json_key, text_key) {
            (Some(a), Some(b)) => a.min(b),
            (Some(a), None) | (None, Some(a)) => a,
            (None, None) => break,
        };
        out.push_str(&rest[..cut]);
        out.push_str("<wall-clock>");
        // The value: a number (JSON: digits, '.', 'e', '-', '+'; text: the same).
        let value_len = rest[cut..]
            .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+')))
            .unwrap_or(rest.len() - cut);
        assert!(value_len > 0, "no number after a wall-clock key: {text}");
        rest = &rest[cut + value_len..];
    }
    out.push_str(rest);
    out
}

/// Run `timestep args` in `cwd` with `RAYON_NUM_THREADS = threads`; return stdout bytes.
fn stdout_with_threads(cwd: &std::path::Path, args: &[&str], threads: &str) -> Vec<u8> {
    let out = Command::new(env!("CARGO_BIN_EXE_timestep"))
        .args(args)
        .current_dir(cwd)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?} with {threads} threads: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// Assert byte-identical stdout (wall clock cut out): a run at 1 thread, then one at each of
/// 1, 2, 4 threads.
pub fn assert_deterministic(args: &[&str]) {
    let cwd = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let first = String::from_utf8(stdout_with_threads(cwd, args, "1")).unwrap();
    assert!(!first.is_empty(), "{args:?} printed nothing");
    let first = strip_wall_clock(&first);
    for threads in THREADS {
        let again = String::from_utf8(stdout_with_threads(cwd, args, threads)).unwrap();
        assert_eq!(
            first,
            strip_wall_clock(&again),
            "{args:?} differs with {threads} threads"
        );
    }
}

/// Assert the `--out` file of `args` is byte-identical: a run at 1 thread, then one at each
/// thread count.
pub fn assert_trajectory_deterministic(name: &str, args: &[&str]) {
    let dir = temp_dir(&format!("determinism-{name}"));
    let mut full: Vec<&str> = args.to_vec();
    full.extend(["--out", name]);
    stdout_with_threads(&dir, &full, "1");
    let first = std::fs::read(dir.join(name)).unwrap();
    assert!(first.len() > 100, "{name}: almost empty trajectory");
    for threads in THREADS {
        std::fs::remove_file(dir.join(name)).unwrap();
        stdout_with_threads(&dir, &full, threads);
        let again = std::fs::read(dir.join(name)).unwrap();
        assert!(
            first == again,
            "{name} of {args:?} differs with {threads} threads"
        );
    }
}

#[test]
fn the_wall_clock_cut_removes_only_the_timing_values() {
    let json = r#"{"a":1.5,"seconds":0.218214343,"setup_seconds":1e-5,"b":[2.0]}"#;
    assert_eq!(
        strip_wall_clock(json),
        r#"{"a":1.5,"seconds":<wall-clock>,"setup_seconds":<wall-clock>,"b":[2.0]}"#
    );
    let text = "steps 50  wall time 0.223 s\nenergy 1.0 J";
    assert_eq!(
        strip_wall_clock(text),
        "steps 50  wall time <wall-clock> s\nenergy 1.0 J"
    );
    // Anything else that differs still differs.
    assert_ne!(
        strip_wall_clock(r#"{"seconds":1,"x":1.0}"#),
        strip_wall_clock(r#"{"seconds":2,"x":1.0000000000000002}"#)
    );
}

#[test]
fn run_json_and_text_are_byte_identical() {
    // RAYON_NUM_THREADS only matters where rayon runs work: at `--threads 2` on cloth-64 faer's
    // parallel kernels take large supernodes, on one worker at RAYON_NUM_THREADS 1 and on two
    // or four at 2 and 4 (the cases of `threads_flag_gives_the_same_bits_for_every_implicit_method`).
    // At the default `--threads 1`, or on cloth-8, the variable would change nothing.
    for method in ["backward-euler", "bdf2", "linearized-backward-euler"] {
        let json = run_args(
            "cloth-64",
            method,
            "0.02",
            "0.04",
            &["--threads", "2", "--json"],
        );
        assert_deterministic(&json);
        // The text summary of one of them: its own formatting of the same run.
        if method == "backward-euler" {
            assert_deterministic(&json[..json.len() - 1]);
        }
    }
    // An explicit method: the same bits run after run (no rayon work here).
    let rk4 = [
        "run", "--scene", "chain-8", "--method", "rk4", "--dt", "0.001", "--json",
    ];
    assert_deterministic(&rk4);
    assert_deterministic(&rk4[..rk4.len() - 1]);
}

#[test]
fn trajectory_files_are_byte_identical() {
    let args = [
        "run",
        "--scene",
        "cloth-8",
        "--method",
        "backward-euler",
        "--dt",
        "0.02",
        "--json",
    ];
    assert_trajectory_deterministic("traj.csv", &args);
    assert_trajectory_deterministic("traj.jsonl", &args);
    assert_trajectory_deterministic("traj.json", &args);
    assert_trajectory_deterministic("traj.pc2", &args);
}

#[test]
fn every_implicit_method_and_linear_solver_is_deterministic() {
    let methods = ["backward-euler", "implicit-midpoint", "bdf2"];
    for method in methods {
        for linear in ["direct", "mixed", "lagged", "full-newton"] {
            assert_deterministic(&run_args(
                "cloth-8",
                method,
                "0.02",
                "0.5",
                &["--linear-solver", linear, "--json"],
            ));
        }
    }
    for linear in [None, Some("lagged")] {
        assert_deterministic(&linearized_cloth8_args(linear));
    }
}

#[test]
fn methods_and_convergence_are_byte_identical() {
    assert_deterministic(&["methods", "--json"]);
    assert_deterministic(&["methods"]);
    let conv = [
        "convergence",
        "--scene",
        "damped-oscillator",
        "--method",
        "bdf2",
        "--json",
    ];
    assert_deterministic(&conv);
    assert_deterministic(&conv[..conv.len() - 1]);
}

#[test]
fn stability_and_dt_limit_are_byte_identical_across_thread_counts() {
    // dt-limit bisects the methods in parallel (rayon): threads change who does which work,
    // and the result must not depend on it.
    assert_deterministic(&["stability", "--method", "rk4", "--json"]);
    assert_deterministic(&["stability", "--method", "rk4"]);
    for scene in ["damped-oscillator", "chain-8"] {
        assert_deterministic(&["dt-limit", "--scene", scene, "--json"]);
        assert_deterministic(&["dt-limit", "--scene", scene]);
    }
}

#[test]
fn an_interrupted_run_leaves_no_file_under_the_final_name() {
    let dir = temp_dir("interrupted");
    let out = dir.join("traj.csv");
    let mut child = Command::new(env!("CARGO_BIN_EXE_timestep"))
        .args([
            "run",
            "--scene",
            "cloth-16",
            "--method",
            "rk4",
            "--dt",
            "0.00001",
            "--out",
            out.to_str().unwrap(),
        ])
        .spawn()
        .unwrap();
    // Wait until the run has started writing, then kill it.
    let temp = dir.join("traj.csv.tmp");
    for _ in 0..200 {
        if temp.exists()
            && std::fs::metadata(&temp)
                .map(|m| m.len() > 0)
                .unwrap_or(false)
        {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(temp.exists(), "the run never started writing");
    assert!(!out.exists(), "a truncated file carries the final name");
}

#[test]
fn threads_flag_gives_the_same_bits_for_every_implicit_method() {
    // On cloth-64 faer's parallel kernels run on large supernodes, where its parallel
    // triangular solves would change last bits (docs/newton.md, "Threads"): only the
    // factorizations take the threads. The JSON differs only in `threads`.
    for method in [
        "backward-euler",
        "bdf2",
        "implicit-midpoint",
        "linearized-backward-euler",
    ] {
        // `--threads` asks faer for that many tasks; RAYON_NUM_THREADS sizes the pool that runs
        // them, so `--threads 2` runs on one worker at RAYON_NUM_THREADS=1 and on two at 2.
        let run = |threads: &str, pool: &str| {
            let args = run_args(
                "cloth-64",
                method,
                "0.02",
                "0.04",
                &["--json", "--threads", threads],
            );
            let cwd = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
            String::from_utf8(stdout_with_threads(cwd, &args, pool)).unwrap()
        };
        let (one, two, two_on_one) = (run("1", "2"), run("2", "2"), run("2", "1"));
        assert!(one.contains("\"threads\":1,"), "{one}");
        assert!(two.contains("\"threads\":2,"), "{two}");
        assert_eq!(
            strip_wall_clock(&one),
            strip_wall_clock(&two).replace("\"threads\":2,", "\"threads\":1,"),
            "{method}: --threads 2 changed the result"
        );
        assert_eq!(
            strip_wall_clock(&two),
            strip_wall_clock(&two_on_one),
            "{method}: --threads 2 at RAYON_NUM_THREADS 1 and 2 differ"
        );
    }
}
