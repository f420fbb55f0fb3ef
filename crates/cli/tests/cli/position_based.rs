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
