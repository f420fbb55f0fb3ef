//! Issue 27, parts 1 and 2: `run --method xpbd --tethers SLACK --order scene|coloured`, their
//! JSON fields, `--threads` for xpbd, and the refusals (docs/errors.md, rows 59-62).
use crate::util::{temp_dir, timestep, timestep_in};

const SUBSTEP: &str = "0.0016666666666666668";

fn xpbd(extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "run", "--scene", "cloth-8", "--method", "xpbd", "--dt", SUBSTEP, "--t-end", "0.1",
        "--json",
    ];
    args.extend_from_slice(extra);
    timestep(&args).json()
}

#[test]
fn tethers_and_order_are_in_the_json() {
    let plain = xpbd(&[]);
    assert!(plain["tethers"].is_null(), "{plain}");
    assert_eq!(plain["order"], "coloured", "the default order");
    assert!(plain["threads"].is_null(), "the default pool: {plain}");
    let scene = xpbd(&["--order", "scene"]);
    assert_eq!(scene["order"], "scene");
    assert_ne!(
        scene["final_x"], plain["final_x"],
        "scene order is another Gauss-Seidel order"
    );
    let tethered = xpbd(&["--tethers", "1.05", "--order", "coloured", "--threads", "1"]);
    assert_eq!(tethered["tethers"], 1.05);
    assert_eq!(tethered["order"], "coloured");
    assert_eq!(tethered["threads"], 1);
    assert_ne!(
        tethered["final_x"], plain["final_x"],
        "tethers changed nothing"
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
    assert!(rk4["tethers"].is_null() && rk4["order"].is_null(), "{rk4}");
}

#[test]
fn xpbd_gives_the_same_bits_on_one_and_two_threads() {
    // cloth-64: its colours are large enough to be split across two threads.
    for order in ["scene", "coloured"] {
        let run = |threads| {
            let mut args = vec![
                "run",
                "--scene",
                "cloth-64",
                "--method",
                "xpbd",
                "--dt",
                SUBSTEP,
                "--t-end",
                "0.02",
                "--json",
                "--tethers",
                "1",
                "--order",
                order,
                "--threads",
            ];
            args.push(threads);
            timestep(&args).json()
        };
        let (one, two) = (run("1"), run("2"));
        assert_eq!(one["final_x"], two["final_x"], "{order}");
        assert_eq!(one["final_v"], two["final_v"], "{order}");
    }
}

#[test]
fn bad_tethers_and_orders_are_refused_before_any_work() {
    let run = |extra: &[&str]| {
        let mut args = vec!["run", "--scene", "cloth-4", "--dt", SUBSTEP];
        args.extend_from_slice(extra);
        timestep(&args)
    };
    run(&["--method", "rk4", "--tethers", "1"])
        .fails_with(&["--method: method 'rk4' has no tethers: --tethers applies to xpbd"]);
    for bad in ["0.99", "NaN", "inf", "-1"] {
        run(&["--method", "xpbd", "--tethers", bad]).fails_with(&[&format!(
            "--tethers: tether slack must be a finite number >= 1, got {}",
            bad.parse::<f64>().unwrap()
        )]);
    }
    run(&["--method", "symplectic-euler", "--order", "coloured"]).fails_with(&[
        "--method: method 'symplectic-euler' has no constraint order: --order applies to xpbd",
    ]);
    run(&["--method", "xpbd", "--order", "diagonal"])
        .fails_with(&["invalid value 'diagonal' for '--order <ORDER>'"]);
    // A scene without a pinned particle.
    let dir = temp_dir("issue_027_no_pins");
    std::fs::write(
        dir.join("free.toml"),
        "name = \"free\"\nt_end = 1.0\n[[particles]]\nposition = [0.0, 0.0, 0.0]\nmass = 1.0\n\
         [[particles]]\nposition = [1.0, 0.0, 0.0]\nmass = 1.0\n[[springs]]\nparticles = [0, 1]\nk = 10.0\n",
    )
    .unwrap();
    let args = [
        "run",
        "--scene",
        "free.toml",
        "--method",
        "xpbd",
        "--dt",
        "0.01",
        "--tethers",
        "1",
    ];
    timestep_in(&dir, &args).fails_with(&[
        "setting up xpbd for free: tethers need a pinned particle: the system has none",
    ]);
}
