//! `timestep work-precision`: outputs, the cache, and bad input refused before any work.
use crate::util::*;

#[test]
fn writes_every_output_and_reuses_the_cached_reference() {
    let dir = temp_dir("cli-work-precision");
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    let args = [
        "work-precision",
        "--scene",
        "oscillator",
        "--method",
        "heun",
        "rk4",
        "--t-end",
        "2",
        "--repeats",
        "1",
        "--out",
        out_s,
    ];
    let text = timestep_in(&dir, &args).ok();
    assert!(text.contains("reference: rk4 at dt ="), "{text}");
    assert!(text.contains("| error (m) | cheapest |"), "{text}");
    for f in [
        "work-precision.svg",
        "error-vs-dt.svg",
        "points.json",
        "cheapest.md",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    for svg in ["work-precision.svg", "error-vs-dt.svg"] {
        let t = std::fs::read_to_string(out.join(svg)).unwrap();
        roxmltree::Document::parse(&t).unwrap_or_else(|e| panic!("{svg}: {e}"));
    }
    let caches = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with("reference-")
        })
        .count();
    assert_eq!(caches, 1);
    let first_file = std::fs::read_to_string(out.join("points.json")).unwrap();
    let again = timestep_in(&dir, &args).ok();
    assert!(
        again.contains("(reference loaded from the cache in --out)"),
        "{again}"
    );

    // --json prints points.json: the same points as the file.
    let mut json_args = args.to_vec();
    json_args.push("--json");
    let v = timestep_in(&dir, &json_args).json();
    let points = v["points"].as_array().unwrap();
    assert_eq!(points.len(), 16);
    assert!(points
        .iter()
        .all(|p| p["method"] == "heun" || p["method"] == "rk4"));
    // Every field of every point but the wall times, against the file this run wrote and the
    // file of the first run (its reference computed, not loaded from the cache).
    let this_file = std::fs::read_to_string(out.join("points.json")).unwrap();
    for (which, text) in [("this run's", &this_file), ("the first run's", &first_file)] {
        let file: serde_json::Value = serde_json::from_str(text).unwrap();
        let file_points = file["points"].as_array().unwrap();
        assert_eq!(file_points.len(), points.len(), "{which} points.json");
        for (printed, written) in points.iter().zip(file_points) {
            assert_eq!(
                without_wall_times(printed),
                without_wall_times(written),
                "--json and {which} points.json differ"
            );
        }
    }
    assert!(v["reference"]["description"]
        .as_str()
        .unwrap()
        .contains("dt/2 differs by"));
    // The points file's start dts come from the stable dt: 1/30 s caps both on the oscillator.
    for s in v["starts"].as_array().unwrap() {
        assert_eq!(s["start_dt"].as_f64().unwrap(), 1.0 / 30.0);
    }
}

/// A point without its wall-clock fields (`seconds`, `*_seconds`), every other field kept.
fn without_wall_times(point: &serde_json::Value) -> serde_json::Value {
    let mut p = point.as_object().expect("a point is an object").clone();
    p.retain(|k, _| !k.ends_with("seconds"));
    assert!(p.len() >= 8, "too few fields left: {p:?}");
    serde_json::Value::Object(p)
}

#[test]
fn bad_input_is_refused_before_any_work() {
    let dir = temp_dir("cli-work-precision-bad");
    let blocker = dir.join("a-file");
    std::fs::write(&blocker, "not a directory").unwrap();
    // `--out` whose last component no file system accepts (over 255 bytes): refused only
    // after its parent could have been created, so the `--out` case passes `fresh` too.
    let too_long = "x".repeat(300);
    // And `--out` under a file: refused with the same words.
    let under_a_file = blocker.join("out");
    let cases: [(Vec<&str>, Vec<&str>); 8] = [
        (
            vec!["--method", "rk5"],
            vec!["--method (or `all`)", "rk5", "forward-euler"],
        ),
        (
            vec!["--budget", "0"],
            vec!["--budget must be a positive", "got 0"],
        ),
        (vec!["--budget", "-1"], vec!["--budget", "got -1"]),
        (
            vec!["--reference-budget", "0"],
            vec!["--reference-budget must be a positive", "got 0"],
        ),
        (
            vec!["--reference-budget", "inf"],
            vec!["--reference-budget", "got inf"],
        ),
        (
            vec!["--repeats", "0"],
            vec!["--repeats must be a whole number >= 1"],
        ),
        (vec!["--out"], vec!["--out", "cannot write there"]),
        (
            vec!["--out", under_a_file.to_str().unwrap()],
            vec!["--out", "cannot write there"],
        ),
    ];
    for (k, (extra, needles)) in cases.into_iter().enumerate() {
        let fresh = dir.join(format!("fresh-{k}"));
        let mut args = vec!["work-precision", "--scene", "cloth-32"];
        let fresh_s = fresh.to_str().unwrap().to_string();
        let bad_out = fresh.join(&too_long);
        let bad_out_s = bad_out.to_str().unwrap().to_string();
        if extra == ["--out"] {
            // The `--out` case: `--out fresh/<300 bytes>`.
            args.extend(["--out", bad_out_s.as_str()]);
        } else if !extra.contains(&"--out") {
            args.extend(["--out", fresh_s.as_str()]);
        }
        if extra != ["--out"] {
            args.extend(extra);
        }
        let start = std::time::Instant::now();
        let run = timestep_in(&dir, &args);
        run.fails_with(&needles);
        assert_eq!(run.output.status.code(), Some(2), "{args:?}");
        // Refused before any work: nothing written, and far sooner than cloth-32's sweep.
        assert!(!fresh.exists(), "{args:?} created --out before refusing");
        assert!(
            start.elapsed().as_secs_f64() < 60.0,
            "{args:?} did work first"
        );
    }
}

#[test]
fn reference_budget_ends_the_reference_halving() {
    // On the pendulum (axial mode 100 rad/s) the first reference dt misses the 1e-9 m
    // check, so the default budget (30 s) lets it halve; a budget of 1e-9 s stops the
    // halving after the first check run, and the description says why.
    let dir = temp_dir("cli-work-precision-reference-budget");
    let base = [
        "work-precision",
        "--scene",
        "pendulum",
        "--method",
        "rk4",
        "--t-end",
        "0.5",
        "--repeats",
        "1",
        "--json",
    ];
    let default = timestep_in(&dir, &base).json();
    let halvings = default["reference"]["halvings"].as_u64().unwrap();
    assert!(halvings > 0, "{}", default["reference"]);
    let mut tight = base.to_vec();
    tight.extend(["--reference-budget", "1e-9"]);
    let v = timestep_in(&dir, &tight).json();
    let r = &v["reference"];
    assert_eq!(r["halvings"].as_u64(), Some(0), "{r}");
    assert_eq!(r["checks"].as_array().unwrap().len(), 1, "{r}");
    let text = r["description"].as_str().unwrap();
    assert!(
        text.contains("none after a check run over 0.000000001 s"),
        "{text}"
    );
    // --reference-halvings caps the halvings the default budget allowed.
    let mut capped = base.to_vec();
    capped.extend(["--reference-halvings", "0"]);
    let r = &timestep_in(&dir, &capped).json()["reference"];
    assert_eq!(r["halvings"].as_u64(), Some(0), "{r}");
    assert!(
        r["description"]
            .as_str()
            .unwrap()
            .contains("at most 0 halvings"),
        "{r}"
    );
}

#[test]
fn embedded_pairs_are_swept_over_tolerances() {
    let v = timestep(&[
        "work-precision",
        "--scene",
        "damped-oscillator",
        "--method",
        "tsit5",
        "--repeats",
        "1",
        "--json",
    ])
    .json();
    let points = v["points"].as_array().unwrap();
    let tols: Vec<f64> = points.iter().map(|p| p["rtol"].as_f64().unwrap()).collect();
    assert_eq!(tols, [1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8]);
    for p in points {
        assert_eq!(p["atol"], p["rtol"]);
        for field in [
            "method",
            "dt",
            "steps",
            "error",
            "energy_error",
            "seconds",
            "diverged",
            "resolved",
        ] {
            assert!(p.get(field).is_some(), "{field} missing in {p}");
        }
    }
    // Tighter tolerance, smaller error: from 1e-3 on, each decade takes it down.
    let errs: Vec<f64> = points
        .iter()
        .map(|p| p["error"].as_f64().unwrap())
        .collect();
    assert!(errs.windows(2).skip(1).all(|w| w[1] < w[0]), "{errs:?}");
    assert_eq!(v["starts"][0]["stable_dt"], "tolerance");
}
