//! `advise`'s tie (issues 22, 28, 30): both branches asserted on every run. The ranking is
//! arithmetic on the calibrated costs cached in `TIMESTEP_CACHE_DIR`, so planting two costs
//! 5% apart must give a tie, and 2x apart must not, whatever the machine's load.
use crate::util::{fresh_cache_dir, timestep_cached};
use serde_json::Value;
use std::path::Path;

const ARGS: [&str; 3] = ["advise", "--scene", "damped-oscillator"];

fn advise_json(cache: &Path) -> Value {
    let mut args = ARGS.to_vec();
    args.push("--json");
    timestep_cached(Path::new(env!("CARGO_MANIFEST_DIR")), cache, &args).json()
}

fn advise_text(cache: &Path) -> String {
    timestep_cached(Path::new(env!("CARGO_MANIFEST_DIR")), cache, &ARGS).ok()
}

fn f(c: &Value, key: &str) -> f64 {
    c[key].as_f64().unwrap_or_else(|| panic!("{key} in {c}"))
}

/// Replace the calibrated step cost `old` (s per step, as the cache keeps it: the hex digits
/// of its bits) by `new` in the cache's cost file.
fn plant_cost(cache: &Path, old: f64, new: f64) {
    let (old, new) = (
        format!("{:016x}", old.to_bits()),
        format!("{:016x}", new.to_bits()),
    );
    let file = std::fs::read_dir(cache)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("advice-costs-"))
        })
        .expect("advise wrote no cost file");
    let text = std::fs::read_to_string(&file).unwrap();
    let mut hits = 0;
    let planted: String = text
        .lines()
        .map(|line| {
            let mut fields: Vec<&str> = line.split(' ').collect();
            if fields.get(1) == Some(&old.as_str()) {
                hits += 1;
                fields[1] = &new;
            }
            fields.join(" ") + "\n"
        })
        .collect();
    assert!(hits >= 1, "cost {old} not in {}:\n{text}", file.display());
    std::fs::write(&file, planted).unwrap();
}

/// Plant per simulated second the best at half its calibrated cost and the loser at `ratio`
/// times that.
fn plant_pair(cache: &Path, best: &Value, loser: &Value, ratio: f64) {
    let target = 0.5 * f(best, "cost_per_simulated_second");
    plant_cost(cache, f(best, "step_seconds"), target * f(best, "dt"));
    plant_cost(
        cache,
        f(loser, "step_seconds"),
        ratio * target * f(loser, "dt"),
    );
}

/// The recommendation and the first usable loser after it, neither with Newton iterations
/// (whose cost the advice may rescale by counted iterations), from a first, calibrating run.
fn calibrated_pair(cache: &Path) -> (Value, Value) {
    let out = advise_json(cache);
    let list = out["candidates"].as_array().unwrap();
    let best = list[0].clone();
    assert_eq!(best["verdict"], "recommended", "{out}");
    assert_ne!(best["kind"], "implicit", "{out}");
    let loser = list
        .iter()
        .find(|c| c["verdict"] == "costlier" && c["kind"] != "implicit")
        .unwrap_or_else(|| panic!("no explicit costlier candidate: {out}"))
        .clone();
    (best, loser)
}

#[test]
fn costs_within_ten_percent_tie_in_json_and_text() {
    let cache = fresh_cache_dir();
    let (best, loser) = calibrated_pair(&cache);
    plant_pair(&cache, &best, &loser, 1.05);
    let out = advise_json(&cache);
    let tie: Vec<&str> = out["tie"]
        .as_array()
        .unwrap_or_else(|| panic!("no tie: {out}"))
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let registry = crate::advise::method_names();
    let mut names = vec![
        best["method"].as_str().unwrap(),
        loser["method"].as_str().unwrap(),
    ];
    // The one earlier in the registry leads the tie and is recommended.
    names.sort_by_key(|m| registry.iter().position(|r| r == m).unwrap());
    assert_eq!(tie, names, "{out}");
    assert_eq!(out["recommendation"], names[0], "{out}");
    let list = out["candidates"].as_array().unwrap();
    assert_eq!(
        (&list[0]["method"], &list[0]["verdict"]),
        (&Value::from(names[0]), &Value::from("recommended")),
        "{out}"
    );
    assert_eq!(
        (&list[1]["method"], &list[1]["verdict"]),
        (&Value::from(names[1]), &Value::from("tie")),
        "{out}"
    );
    assert!(list[2..].iter().all(|c| c["verdict"] != "tie"), "{out}");
    // The text says the same in its last line.
    let text = advise_text(&cache);
    let last = text.lines().last().unwrap();
    assert!(
        last.starts_with(&format!(
            "recommendation: tie between {} and {} (within 10% of the calibrated cost): {} (",
            names[0], names[1], names[0]
        )),
        "{text}"
    );
}

#[test]
fn costs_twice_apart_do_not_tie() {
    let cache = fresh_cache_dir();
    let (best, loser) = calibrated_pair(&cache);
    // Every other candidate already cost at least the best's old cost, twice the new one.
    plant_pair(&cache, &best, &loser, 2.0);
    let out = advise_json(&cache);
    assert!(out["tie"].is_null(), "{out}");
    assert_eq!(out["recommendation"], best["method"], "{out}");
    let list = out["candidates"].as_array().unwrap();
    assert!(list.iter().all(|c| c["verdict"] != "tie"), "{out}");
    let text = advise_text(&cache);
    let last = text.lines().last().unwrap();
    assert!(
        last.starts_with(&format!(
            "recommendation: {} (",
            best["method"].as_str().unwrap()
        )),
        "{text}"
    );
}
