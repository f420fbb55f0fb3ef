//! Same input, same numbers, for the commands whose output mixes results with wall times:
//! `work-precision`, `advise` and `report` run at `RAYON_NUM_THREADS` 1, 2 and 4 and give the
//! same JSON once the wall-clock values, and what is chosen by them, are cut out
//! (docs/reliability.md, "Determinism"). The error-controlled pairs, whose output has no
//! choice by time, are compared byte for byte as `run` is.
use crate::determinism::{assert_deterministic, assert_trajectory_deterministic};
use serde_json::{Map, Value};
use std::path::Path;
use std::process::Command;

/// Thread counts the doc promises (docs/reliability.md, "Determinism").
const THREADS: [&str; 3] = ["1", "2", "4"];

/// `value` without wall-clock keys (`seconds`, `*_seconds`) and without `derived` (values
/// chosen or computed from wall times), at every depth.
fn without_wall_clock(value: &Value, derived: &[&str]) -> Value {
    match value {
        Value::Object(o) => Value::Object(
            o.iter()
                .filter(|(k, _)| !k.ends_with("seconds") && !derived.contains(&k.as_str()))
                .map(|(k, v)| (k.clone(), without_wall_clock(v, derived)))
                .collect::<Map<String, Value>>(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(|v| without_wall_clock(v, derived)).collect()),
        v => v.clone(),
    }
}

/// Run `timestep args` (each `{dir}` replaced by a fresh directory) with
/// `RAYON_NUM_THREADS = threads` and its cache in `cache`; stdout parsed as JSON.
fn json_with_threads(args: &[&str], threads: &str, name: &str, cache: &Path) -> Value {
    let dir = crate::util::temp_dir(&format!("determinism-timed-{name}-{threads}"));
    let args: Vec<String> = args
        .iter()
        .map(|a| a.replace("{dir}", dir.join("out").to_str().unwrap()))
        .collect();
    let out = Command::new(env!("CARGO_BIN_EXE_timestep"))
        .args(&args)
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")))
        .env("RAYON_NUM_THREADS", threads)
        .env("TIMESTEP_CACHE_DIR", cache)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?} with {threads} threads: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{args:?}: bad JSON ({e})"))
}

/// The JSON of `args` at each thread count, wall clock and `derived` cut; each compared with
/// the first with `compare`. Returns the first, cut. The runs share one cache folder (one
/// machine and binary): `advise` calibrates its step costs in the first run and the others
/// read them (docs/advice.md, "What is cached").
fn assert_same_numbers(
    name: &str,
    args: &[&str],
    derived: &[&str],
    compare: fn(&Value, &Value, &str),
) -> Value {
    let cache = crate::util::temp_dir(&format!("determinism-timed-{name}-cache"));
    let runs: Vec<Value> = THREADS
        .iter()
        .map(|t| without_wall_clock(&json_with_threads(args, t, name, &cache), derived))
        .collect();
    for (threads, run) in THREADS.iter().zip(&runs).skip(1) {
        compare(&runs[0], run, &format!("{name}: 1 and {threads} threads"));
    }
    runs.into_iter().next().unwrap()
}

fn equal(a: &Value, b: &Value, what: &str) {
    assert!(a == b, "{what} differ:\n{a:#}\n{b:#}");
}

#[test]
fn work_precision_gives_the_same_points_at_every_thread_count() {
    // The stable-dt bisections of the four methods and the first reference pair run in
    // parallel; every point's dt, steps, error and energy error must not depend on it. The
    // cheapest table is not in the JSON (it is chosen by wall time).
    let args = [
        "work-precision",
        "--scene",
        "oscillator",
        "--method",
        "heun",
        "rk4",
        "dopri5",
        "backward-euler",
        "--t-end",
        "2",
        "--repeats",
        "1",
        "--json",
    ];
    let first = assert_same_numbers("work-precision", &args, &[], equal);
    let points = first["points"].as_array().unwrap();
    assert!(points.len() > 20, "{first:#}");
    assert!(points[0].get("error").is_some() && points[0].get("seconds").is_none());
}

#[test]
fn advise_gives_the_same_candidates_at_every_thread_count() {
    // Ranks, verdicts, reasons and the recommendation follow the calibrated costs, which the
    // first run caches and the others read (issue 28): with them every number but the
    // measured wall times (substeps, dt, limits, the reference, the checked errors, the
    // ranking) must not depend on the thread count.
    let args = [
        "advise",
        "--scene",
        "chain-4",
        "--frame",
        "0.05",
        "--tolerance",
        "1e-3",
        "--json",
    ];
    // Measured wall time of the accuracy runs: information, not a ranking key.
    let derived = ["measured_seconds_per_simulated_second"];
    let first = assert_same_numbers("advise", &args, &derived, equal);
    let checked = first["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| !c["error"].is_null())
        .count();
    assert!(checked >= 1, "no candidate was checked: {first:#}");
}

/// The report's summaries compared whole, except each work-precision sweep's points: a
/// method's sweep stops when a run exceeds the wall-time budget, so one run may have more of
/// them, and the points both runs have (per method, in sweep order) must be the same.
fn same_report(a: &Value, b: &Value, what: &str) {
    let take_points = |v: &Value| {
        let mut v = v.clone();
        let sweeps: Vec<Value> = v["work_precision"]
            .as_array_mut()
            .unwrap()
            .iter_mut()
            .map(|w| w.as_object_mut().unwrap().remove("points").unwrap())
            .collect();
        (v, sweeps)
    };
    let ((ra, pa), (rb, pb)) = (take_points(a), take_points(b));
    equal(&ra, &rb, what);
    for (sa, sb) in pa.iter().zip(&pb) {
        let of = |s: &Value, m: &str| -> Vec<Value> {
            let pts = s.as_array().unwrap().iter();
            pts.filter(|p| p["method"] == m).cloned().collect()
        };
        let methods: std::collections::BTreeSet<&str> = sa
            .as_array()
            .unwrap()
            .iter()
            .chain(sb.as_array().unwrap())
            .map(|p| p["method"].as_str().unwrap())
            .collect();
        for m in methods {
            let (xa, xb) = (of(sa, m), of(sb, m));
            let n = xa.len().min(xb.len());
            assert!(n > 0, "{what}: {m} has no point in one run");
            assert!(
                xa[..n] == xb[..n],
                "{what}: {m}'s points differ:\n{xa:?}\n{xb:?}"
            );
        }
    }
}

#[test]
fn report_gives_the_same_numbers_at_every_thread_count() {
    // Wall-derived: each `*seconds`, the frame budget's milliseconds and winners, the
    // cheapest method per error level (picked by time), and the work-precision sweeps that a
    // run over the wall-time budget cut short (`stopped_early`). The stability regions, the
    // stable-dt bisections and the energy runs run in parallel; their numbers must not move.
    let args = ["report", "--quick", "--json", "--out", "{dir}"];
    let derived = [
        "ms_per_frame",
        "winners",
        "cheapest",
        "index",
        "stopped_early",
    ];
    let first = assert_same_numbers("report", &args, &derived, same_report);
    assert!(first["stable_dt"].as_array().is_some_and(|a| !a.is_empty()));
}

#[test]
fn error_controlled_pairs_are_byte_identical_at_every_thread_count() {
    for method in ["bs3", "dopri5", "tsit5"] {
        let args = [
            "run", "--scene", "chain-16", "--method", method, "--rtol", "1e-6", "--atol", "1e-6",
            "--t-end", "1", "--json",
        ];
        assert_deterministic(&args);
        assert_deterministic(&args[..args.len() - 1]);
        // Frames by dense output every 0.05 s on a cloth the controller keeps rejecting on.
        let frames = [
            "run", "--scene", "cloth-8", "--method", method, "--rtol", "1e-4", "--dt", "0.05",
            "--every", "1", "--t-end", "0.5", "--json",
        ];
        assert_trajectory_deterministic(&format!("{method}-frames.csv"), &frames);
    }
}
