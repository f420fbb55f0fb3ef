//! `timestep stability` and `timestep dt-limit` (issue 4), run through the built binary.
use crate::util::{temp_dir, timestep as run};
use serde_json::Value;
use std::process::Output;

fn timestep(args: &[&str]) -> Output {
    run(args).output
}

/// Run, require success, show everything on failure.
fn ok(args: &[&str]) -> String {
    run(args).ok()
}

fn json(args: &[&str]) -> Vec<Value> {
    let s = ok(args);
    serde_json::from_str::<Vec<Value>>(&s).unwrap_or_else(|e| panic!("{e}: {s}"))
}

fn entry<'a>(list: &'a [Value], method: &str) -> &'a Value {
    list.iter()
        .find(|e| e["method"] == method)
        .unwrap_or_else(|| panic!("no {method} in {list:?}"))
}

#[test]
fn stability_json_has_the_intercepts_with_inf_zero_and_null() {
    let list = json(&["stability", "--json"]);
    assert_eq!(list.len(), 12);
    for e in &list {
        let keys: Vec<&str> = e.as_object().unwrap().keys().map(|k| k.as_str()).collect();
        for k in ["method", "real_limit", "imag_limit", "oscillator_wdt_limit"] {
            assert!(keys.contains(&k), "{k} missing in {e}");
        }
    }
    let fe = entry(&list, "forward-euler");
    assert!((fe["real_limit"].as_f64().unwrap() + 2.0).abs() < 1e-6);
    assert_eq!(fe["imag_limit"], 0);
    assert_eq!(fe["oscillator_wdt_limit"], 0);
    let rk4 = entry(&list, "rk4");
    assert!((rk4["real_limit"].as_f64().unwrap() + 2.785293563).abs() < 1e-6);
    assert!((rk4["imag_limit"].as_f64().unwrap() - 8f64.sqrt()).abs() < 1e-6);
    let se = entry(&list, "symplectic-euler");
    assert!(se["real_limit"].is_null() && se["imag_limit"].is_null());
    assert!((se["oscillator_wdt_limit"].as_f64().unwrap() - 2.0).abs() < 1e-6);
    let be = entry(&list, "backward-euler");
    for k in ["real_limit", "imag_limit", "oscillator_wdt_limit"] {
        assert_eq!(be[k], "inf", "{k}");
    }
}

#[test]
fn stability_out_writes_plots_and_tables() {
    let dir = temp_dir("stability");
    let d = dir.to_str().unwrap();
    let table = ok(&["stability", "--method", "rk4", "--out", d]);
    assert!(
        table.contains("| rk4 | explicit | -2.785293563 | 2.828427125 |"),
        "{table}"
    );
    for f in ["rk4.svg", "overlay.svg"] {
        let svg = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(svg.contains("<svg") && svg.contains("polyline"), "{f}");
    }
    let j: Vec<Value> =
        serde_json::from_str(&std::fs::read_to_string(dir.join("intercepts.json")).unwrap())
            .unwrap();
    assert_eq!(j.len(), 1);
    assert_eq!(j[0]["method"], "rk4");
    let md = std::fs::read_to_string(dir.join("intercepts.md")).unwrap();
    assert!(md.starts_with("| method |"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn unknown_method_or_scene_exits_2_naming_the_flag() {
    let out = timestep(&["stability", "--method", "euler-ish"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--method") && err.contains("rk4"), "{err}");
    let out = timestep(&["dt-limit", "--scene", "no-such-scene"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--scene"));
    let out = timestep(&["dt-limit", "--scene", "oscillator", "--method", "nope"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn dt_limit_json_on_the_oscillators() {
    let list = json(&["dt-limit", "--scene", "damped-oscillator", "--json"]);
    assert_eq!(list.len(), 12);
    for e in &list {
        let p = &e["dt_predicted"];
        let m = &e["dt_measured"];
        match (p.as_f64(), m.as_f64()) {
            (Some(p), Some(m)) if p > 0.0 => assert!((m / p - 1.0).abs() < 0.01, "{e}"),
            _ => assert_eq!(p, m, "{e}"),
        }
        assert_eq!(e["limiting_springs"], serde_json::json!([0]));
    }
    let fe = entry(&list, "forward-euler");
    assert!((fe["dt_predicted"].as_f64().unwrap() - 0.1).abs() < 1e-9);
    assert_eq!(entry(&list, "backward-euler")["dt_measured"], "inf");
    let one = json(&[
        "dt-limit",
        "--scene",
        "oscillator",
        "--method",
        "forward-euler",
        "--json",
    ]);
    assert_eq!(one.len(), 1);
    assert_eq!(one[0]["dt_predicted"], 0);
    assert_eq!(one[0]["dt_measured"], 0);
}

#[test]
fn dt_limit_table_names_what_limits_the_step() {
    let table = ok(&[
        "dt-limit",
        "--scene",
        "chain-16",
        "--method",
        "velocity-verlet",
    ]);
    assert!(table.contains("limiting springs:"), "{table}");
    assert!(table.contains("velocity-verlet"), "{table}");
    assert!(table.contains("Gershgorin"), "{table}");
}

/// docs/stability.md quotes the intercept table that `.ci/charts-identical` holds equal to
/// `timestep stability --out docs/stability`, and its plot grid shows every method's SVG there.
#[test]
fn the_stability_page_shows_the_committed_table_and_every_plot() {
    let docs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs");
    let page = std::fs::read_to_string(docs.join("stability.md")).unwrap();
    let table = std::fs::read_to_string(docs.join("stability/intercepts.md")).unwrap();
    assert!(
        page.contains(&format!("{}\n", table.trim_end())),
        "docs/stability.md does not quote docs/stability/intercepts.md:\n{table}"
    );
    let rows = table.lines().skip(2).count();
    let mut svgs = 0;
    for entry in std::fs::read_dir(docs.join("stability")).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        if let Some(method) = name.strip_suffix(".svg") {
            svgs += 1;
            assert!(
                page.contains(&format!("(stability/{name})")),
                "docs/stability.md shows no {method} plot"
            );
        }
    }
    // One plot per method of the table, and the overlay.
    assert_eq!(svgs, rows + 1);
}
