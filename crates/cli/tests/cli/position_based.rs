//! `xpbd` and `projective-dynamics` through `timestep run` and `advise --budget-ms`: their
//! options in the JSON, and bad options refused before any work.
use crate::util::timestep;

const FRAME: &str = "0.016666666666666666";

#[test]
fn run_json_reports_iterations_and_acceleration() {
    let xpbd = timestep(&[
        "run", "--scene", "cloth-4", "--method", "xpbd", "--dt", "0.001666", "--json",
    ])
    .json();
    assert_eq!(xpbd["iterations"], 1);
    assert!(xpbd.get("accelerate").is_none(), "{xpbd}");
    assert_eq!(xpbd["steps"], 601);
    let pd = timestep(&[
        "run",
        "--scene",
        "cloth-4",
        "--method",
        "projective-dynamics",
        "--dt",
        FRAME,
        "--iterations",
        "7",
        "--accelerate",
        "chebyshev",
        "--json",
    ])
    .json();
    assert_eq!(
        (pd["iterations"].as_u64(), pd["accelerate"].as_str()),
        (Some(7), Some("chebyshev"))
    );
    // One factorization per step length: 1/60 s, and the last step's `t_end - t`, which the
    // accumulated time may leave an ulp away from it.
    let factorizations = pd["factorizations"].as_u64().unwrap();
    assert!((1..=2).contains(&factorizations), "{pd}");
    // 7 solves a step, and 20 once to measure Chebyshev's radius.
    assert_eq!(pd["linear_iterations"], 60 * 7 + 20, "{pd}");
    assert_eq!(pd["diverged"], false);
    let default = timestep(&[
        "run",
        "--scene",
        "cloth-4",
        "--method",
        "projective-dynamics",
        "--dt",
        FRAME,
        "--json",
    ])
    .json();
    assert_eq!(
        (
            default["iterations"].as_u64(),
            default["accelerate"].as_str()
        ),
        (Some(10), Some("lbfgs"))
    );
    let rk4 = timestep(&[
        "run",
        "--scene",
        "oscillator",
        "--method",
        "rk4",
        "--dt",
        "0.1",
        "--json",
    ])
    .json();
    assert!(
        rk4.get("iterations").is_none() && rk4.get("accelerate").is_none(),
        "{rk4}"
    );
}

#[test]
fn misplaced_and_zero_iterations_are_refused() {
    let run = |extra: &[&str]| {
        let mut args = vec!["run", "--scene", "cloth-4", "--dt", FRAME];
        args.extend_from_slice(extra);
        timestep(&args)
    };
    run(&["--method", "xpbd", "--iterations", "0"])
        .fails_with(&["error: --iterations must be a whole number >= 1, got 0\n"]);
    run(&["--method", "projective-dynamics", "--iterations", "0"])
        .fails_with(&["error: --iterations must be a whole number >= 1, got 0\n"]);
    run(&["--method", "rk4", "--iterations", "3"])
        .fails_with(&["method 'rk4' iterates no fixed number of times: --iterations applies to xpbd and projective-dynamics"]);
    run(&["--method", "xpbd", "--accelerate", "lbfgs"]).fails_with(&[
        "method 'xpbd' has no acceleration: --accelerate applies to projective-dynamics",
    ]);
    run(&["--method", "xpbd", "--tangent", "exact"])
        .fails_with(&["method 'xpbd' assembles no tangent"]);
    run(&[
        "--method",
        "projective-dynamics",
        "--linear-solver",
        "direct",
    ])
    .fails_with(&["method 'projective-dynamics' has no Newton iteration"]);
    run(&["--method", "projective-dynamics", "--accelerate", "fast"])
        .fails_with(&["invalid value 'fast' for '--accelerate <ACCELERATE>'"]);
}

#[test]
fn budget_ms_refuses_bad_budgets_and_other_advice_options() {
    timestep(&["advise", "--scene", "cloth-4", "--budget-ms", "0"])
        .fails_with(&["--budget-ms must be finite numbers > 0 ms, got 0"]);
    timestep(&[
        "advise",
        "--scene",
        "cloth-4",
        "--budget-ms",
        "4",
        "--frame",
        "0.01",
    ])
    .fails_with(&["--budget-ms measures at 60 frames per second"]);
}

#[test]
fn every_option_gives_the_same_bits_run_after_run() {
    // Neither method runs anything in parallel, so the pool size (RAYON_NUM_THREADS 1, 2, 4,
    // which `assert_deterministic` varies) cannot matter; what this checks is that two runs of
    // each option give the same bits.
    use crate::determinism::assert_deterministic;
    let dt = "0.016666666666666666";
    let base = [
        "run",
        "--scene",
        "cloth-16",
        "--dt",
        dt,
        "--t-end",
        "0.5",
        "--json",
        // Plain local/global iterations diverge here: the bits still must repeat.
        "--allow-divergence",
    ];
    let with = |extra: &[&'static str]| {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        args
    };
    assert_deterministic(&with(&["--method", "xpbd", "--iterations", "2"]));
    for accelerate in ["none", "chebyshev", "lbfgs"] {
        assert_deterministic(&with(&[
            "--method",
            "projective-dynamics",
            "--accelerate",
            accelerate,
        ]));
    }
}

/// The candidates docs/advice.md ("The frame-budget table") lists, in order.
fn documented_budget_candidates() -> Vec<String> {
    let mut labels: Vec<String> = [20, 40, 80, 160, 320]
        .iter()
        .map(|n| format!("symplectic-euler x{n}"))
        .collect();
    labels.extend([1, 2, 5, 10, 20, 40].iter().map(|n| format!("xpbd x{n}")));
    labels.extend(
        [(5, 4), (10, 2), (10, 4), (20, 2)]
            .iter()
            .map(|(n, it)| format!("xpbd x{n} {it} it")),
    );
    labels.extend(["backward-euler".into(), "linearized-backward-euler".into()]);
    for a in ["none", "chebyshev", "lbfgs"] {
        labels.extend(
            [5, 10, 20, 50]
                .iter()
                .map(|it| format!("projective-dynamics {a} {it} it")),
        );
    }
    labels
}

/// `advise --budget-ms` succeeding (docs/advice.md): the JSON's reference is RK4 at 1/30720 s,
/// its candidates the standard list with their steps and set-up times, each budget's winner the
/// lowest error among the entries that fit it; the text has the verdict table (a column per
/// method) and one row per run.
#[test]
fn budget_ms_measures_the_standard_candidates_against_rk4_at_a_30720th_of_a_second() {
    let j = timestep(&[
        "advise",
        "--scene",
        "chain-4",
        "--budget-ms",
        "1,4,16",
        "--json",
    ])
    .json();
    assert_eq!(j["scene"], "chain-4");
    assert_eq!(j["frame"].as_f64(), Some(1.0 / 60.0));
    let r = &j["reference"];
    assert_eq!(
        (&r["method"], r["steps_per_frame"].as_u64(), &r["label"]),
        (
            &"rk4".into(),
            Some(30720 / 60),
            &"reference: rk4 x512".into()
        ),
        "{r}"
    );
    let entries = j["entries"].as_array().unwrap();
    let labels: Vec<&str> = entries
        .iter()
        .map(|e| e["label"].as_str().unwrap())
        .collect();
    assert_eq!(labels, documented_budget_candidates(), "{j}");
    for e in entries {
        let label = e["label"].as_str().unwrap();
        let steps = label
            .split_whitespace()
            .find_map(|w| w.strip_prefix('x').and_then(|n| n.parse().ok()))
            .unwrap_or(1);
        assert_eq!(e["steps_per_frame"].as_u64(), Some(steps), "{e}");
        assert!(label.starts_with(e["method"].as_str().unwrap()), "{e}");
        let it = label.strip_suffix(" it").and_then(|l| l.rsplit(' ').next());
        match it {
            Some(n) => assert_eq!(e["iterations"].as_u64(), n.parse().ok(), "{e}"),
            None if e["method"] == "xpbd" => assert_eq!(e["iterations"], 1, "{e}"),
            None => {}
        }
        assert!(e["setup_ms"].as_f64().is_some_and(|t| t >= 0.0), "{e}");
        assert!(e["ms_per_frame"].as_f64().is_some_and(|t| t > 0.0), "{e}");
    }
    let budgets = j["budgets"].as_array().unwrap();
    let listed: Vec<f64> = budgets
        .iter()
        .map(|b| b["budget_ms"].as_f64().unwrap())
        .collect();
    assert_eq!(listed, [1.0, 4.0, 16.0]);
    for b in budgets {
        let lowest = entries
            .iter()
            .filter(|e| e["diverged"] == false && e["error"].is_number())
            .filter(|e| e["ms_per_frame"].as_f64() <= b["budget_ms"].as_f64())
            .min_by(|a, c| {
                a["error"]
                    .as_f64()
                    .unwrap()
                    .total_cmp(&c["error"].as_f64().unwrap())
            })
            .map(|e| e["label"].clone())
            .unwrap_or(serde_json::Value::Null);
        assert_eq!(b["winner"], lowest, "{b}");
    }
    let text = timestep(&["advise", "--scene", "chain-4", "--budget-ms", "1,4,16"]).ok();
    assert!(
        text.starts_with("### chain-4 at 60 frames per second\n"),
        "{text}"
    );
    assert!(
        text.contains("\nReference: reference: rk4 x512, strain "),
        "{text}"
    );
    assert!(
        text.contains(
            "| budget (ms/frame) | winner | symplectic-euler | xpbd | backward-euler | \
             linearized-backward-euler | projective-dynamics |"
        ),
        "{text}"
    );
    for label in
        std::iter::once("reference: rk4 x512".to_string()).chain(documented_budget_candidates())
    {
        assert_eq!(
            text.lines()
                .filter(|l| l.starts_with(&format!("| {label} | ")))
                .count(),
            1,
            "{label}: {text}"
        );
    }
}
