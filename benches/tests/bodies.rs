//! Every benchmark body runs once on `cloth-4` (no timing), so a broken benchmark fails
//! `cargo test`; the group plans keep their documented ids and skips.
use timestep_benches::groups::{at_stable_dt, baseline, dt_limit, step};
use timestep_integrators::method_names;

const SCENE: &str = "cloth-4";

#[test]
fn step_bodies_run_once() {
    let mut group = step::group(&[SCENE]);
    assert_eq!(group.name, "step");
    let ids: Vec<_> = group.cases.iter().map(|c| c.id.clone()).collect();
    let expected: Vec<_> = method_names()
        .iter()
        .map(|m| format!("{m}/{SCENE}"))
        .collect();
    assert_eq!(ids, expected, "every method on a small scene");
    assert!(group.cases.iter().all(|c| c.particles == 16));
    group.run_each_once(3);
}

#[test]
fn step_skips_newton_methods_on_large_cloths() {
    // Planning builds neither the large scenes' steppers nor their mode analysis.
    let group = step::group(&["cloth-64"]);
    let skipped: Vec<_> = group.skipped.iter().map(|s| s.id.as_str()).collect();
    assert_eq!(
        skipped,
        [
            "backward-euler/cloth-64",
            "implicit-midpoint/cloth-64",
            "bdf2/cloth-64"
        ]
    );
    assert!(group
        .cases
        .iter()
        .any(|c| c.id == "linearized-backward-euler/cloth-64"));
}

#[test]
fn at_stable_dt_bodies_run_once_and_write_limits() {
    let dir = std::env::temp_dir().join(format!("timestep-bench-bodies-{}", std::process::id()));
    let json = dir.join("criterion").join("stable-dt.json");
    let mut group = at_stable_dt::group(&[SCENE], &json);
    let text = std::fs::read_to_string(&json).expect("stable-dt.json written");
    let file: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    let limits = file["limits"].as_array().expect("limits array");
    assert_eq!(limits.len(), method_names().len());
    for l in limits {
        let method = l["method"].as_str().unwrap();
        match l["dt"].as_f64() {
            Some(dt) => {
                // The id names the dt; the dt is 0.9 x the limit, capped at 1/60 s.
                let cap = at_stable_dt::CAP;
                let expected = l["limit"].as_f64().map_or(cap, |v| (0.9 * v).min(cap));
                assert_eq!(dt, expected, "{method}");
                let id = format!("{method}/{SCENE}/dt={dt:.4e}");
                assert!(group.cases.iter().any(|c| c.id == id), "{id}");
            }
            None => {
                assert_eq!(
                    l["limit"].as_f64(),
                    Some(0.0),
                    "{method} skipped only at limit 0"
                );
                assert!(group
                    .skipped
                    .iter()
                    .any(|s| s.id == format!("{method}/{SCENE}")));
            }
        }
    }
    assert_eq!(group.cases.len() + group.skipped.len(), limits.len());
    group.run_each_once(1);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn dt_limit_bodies_run_once() {
    let mut group = dt_limit::group(SCENE);
    assert_eq!(group.cases.len(), method_names().len());
    group.run_each_once(1);
}

#[test]
fn baseline_bodies_run_once() {
    // The three bodies of `benches/benches/baseline.rs` (plain loop, step, run loop); the
    // run loop in runs of 4 steps, so 10 iterations cross a restart.
    let dt = 7e-5;
    let mut bodies = [
        baseline::plain_loop_body(SCENE, dt, 2),
        step::step_body(SCENE, "symplectic-euler", dt, 2),
        baseline::run_loop_body(SCENE, "symplectic-euler", dt, 2, 4),
    ];
    for body in &mut bodies {
        body(10);
    }
}

#[test]
fn projective_dynamics_bodies_run_once() {
    use timestep_benches::groups::position_based::{setup_body, step_body};
    for accelerate in timestep_integrators::Acceleration::ALL {
        assert!(step_body(SCENE, 3, accelerate)(2) > std::time::Duration::ZERO);
    }
    assert!(setup_body(SCENE)(1) > std::time::Duration::ZERO);
}
