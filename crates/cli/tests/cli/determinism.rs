//! Same input, same bits: JSON output is byte-identical across runs and rayon thread
//! counts once wall-clock fields (`seconds`, `*_seconds`) are left out.
use crate::util::*;
use std::process::Command;

/// Remove every `seconds` / `*_seconds` field, recursively.
fn strip_seconds(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(map) => {
            map.retain(|k, _| k != "seconds" && !k.ends_with("_seconds"));
            map.values_mut().for_each(strip_seconds);
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(strip_seconds),
        _ => {}
    }
}

fn json_with_threads(args: &[&str], threads: &str) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_timestep"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    strip_seconds(&mut v);
    v.to_string()
}

/// Assert byte-identical JSON over two runs at each of 1, 2 and 4 threads.
pub fn assert_deterministic(args: &[&str]) {
    let first = json_with_threads(args, "1");
    for threads in ["1", "2", "4"] {
        assert_eq!(
            first,
            json_with_threads(args, threads),
            "{args:?} differs with {threads} threads"
        );
    }
}

#[test]
fn run_methods_and_convergence_are_deterministic() {
    assert_deterministic(&[
        "run",
        "--scene",
        "cloth-8",
        "--method",
        "backward-euler",
        "--dt",
        "0.02",
        "--json",
    ]);
    assert_deterministic(&[
        "run", "--scene", "chain-8", "--method", "rk4", "--dt", "0.001", "--json",
    ]);
    assert_deterministic(&["methods", "--json"]);
    assert_deterministic(&[
        "convergence",
        "--scene",
        "oscillator",
        "--method",
        "heun",
        "--json",
    ]);
}

#[test]
fn every_implicit_method_and_linear_solver_is_deterministic() {
    let methods = ["backward-euler", "implicit-midpoint", "bdf2"];
    for method in methods {
        for linear in ["direct", "lagged", "full-newton"] {
            assert_deterministic(&[
                "run",
                "--scene",
                "cloth-8",
                "--method",
                method,
                "--dt",
                "0.02",
                "--t-end",
                "0.5",
                "--linear-solver",
                linear,
                "--json",
            ]);
        }
    }
    assert_deterministic(&[
        "run",
        "--scene",
        "cloth-8",
        "--method",
        "linearized-backward-euler",
        "--dt",
        "0.02",
        "--json",
    ]);
}

#[test]
fn stability_and_dt_limit_are_deterministic_across_thread_counts() {
    // dt-limit bisects methods in parallel (rayon): the result must not depend on it.
    assert_deterministic(&["stability", "--method", "rk4", "--json"]);
    assert_deterministic(&["dt-limit", "--scene", "damped-oscillator", "--json"]);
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
