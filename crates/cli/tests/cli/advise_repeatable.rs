//! Issue 28: `advise` gives the same recommendation, tie and verdicts run after run, with two
//! busy loops beside it, and without `--tolerance` its default tolerance decides like a given
//! one (docs/advice.md, "What is cached" and "Accuracy always").
use crate::util::{temp_dir, timestep, timestep_cached};
use serde_json::Value;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Most time a busy loop spins, should a test hang.
const MAX_BUSY: Duration = Duration::from_secs(900);

/// Threads spinning beside the runs until dropped (at most [`MAX_BUSY`]).
struct BusyLoops {
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<u64>>,
}

impl BusyLoops {
    fn start(n: usize) -> Self {
        let stop = Arc::new(AtomicBool::new(false));
        let threads = (0..n)
            .map(|_| {
                let stop = Arc::clone(&stop);
                std::thread::spawn(move || {
                    let start = Instant::now();
                    let mut spins = 0u64;
                    while !stop.load(Ordering::Relaxed) && start.elapsed() < MAX_BUSY {
                        spins = std::hint::black_box(spins.wrapping_add(1));
                    }
                    spins
                })
            })
            .collect();
        Self { stop, threads }
    }
}

impl Drop for BusyLoops {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// What a user acts on: the recommendation, the tie, and each method's verdict.
fn answer(out: &Value) -> (Value, Value, Vec<(String, String)>) {
    let mut verdicts: Vec<(String, String)> = out["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let name = c["method"].as_str().unwrap().to_string();
            (name, c["verdict"].as_str().unwrap().to_string())
        })
        .collect();
    verdicts.sort();
    (out["recommendation"].clone(), out["tie"].clone(), verdicts)
}

#[test]
fn advice_is_the_same_five_times_beside_two_busy_loops() {
    let _busy = BusyLoops::start(2);
    let cases: [(&str, &[&str]); 2] = [
        ("cloth-16", &["advise", "--scene", "cloth-16", "--json"]),
        (
            "chain-16",
            &[
                "advise",
                "--scene",
                "chain-16",
                "--tolerance",
                "1e-3",
                "--json",
            ],
        ),
    ];
    let cwd = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (name, args) in cases {
        // One cache for the five runs: the same machine and binary, as a user reruns.
        let cache = temp_dir(&format!("advise-repeatable-{name}"));
        let runs: Vec<_> = (0..5)
            .map(|_| answer(&timestep_cached(cwd, &cache, args).json()))
            .collect();
        for (i, run) in runs.iter().enumerate().skip(1) {
            assert_eq!(run, &runs[0], "{name}: run {} differs from run 1", i + 1);
        }
    }
}

#[test]
fn without_a_tolerance_the_default_one_decides_on_a_cloth() {
    // cloth-16 spans x and z from 0 to 1 m, flat at y = 0 (docs/scenes.md): its initial
    // bounding box has the diagonal sqrt 2 m, the default tolerance 1% of it. Before issue
    // 28 this command recommended XPBD x 10, 7.5e-2 m off the reference.
    let out = timestep(&["advise", "--scene", "cloth-16", "--json"]).json();
    let tolerance = 0.01 * 2f64.sqrt();
    assert_eq!(out["tolerance_source"], "default", "{out}");
    assert!((out["tolerance"].as_f64().unwrap() / tolerance - 1.0).abs() < 1e-12);
    let check = out["reference_check_difference"].as_f64().unwrap();
    let list = out["candidates"].as_array().unwrap();
    for c in list {
        let usable = ["recommended", "tie", "costlier", "too-many-substeps"]
            .contains(&c["verdict"].as_str().unwrap());
        let ran = c["measured_error"].as_f64();
        if usable && c["cost_per_simulated_second"].is_number() {
            let error = ran.unwrap_or_else(|| panic!("usable without an error: {c}"));
            assert!(
                error + check <= tolerance,
                "usable above the tolerance: {c}"
            );
        }
        if ["too-dissipative", "too-inaccurate"].contains(&c["verdict"].as_str().unwrap()) {
            assert!(ran.unwrap() + check > tolerance, "{c}");
        }
    }
    let best = &list[0];
    assert_eq!(out["recommendation"], best["method"], "{out}");
    assert!(best["measured_error"].as_f64().unwrap() + check <= tolerance);
}
