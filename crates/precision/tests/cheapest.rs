//! The cheapest-method table with three methods competing, diverged and unresolved points
//! among them: each level's winner and runner-up worked out by hand from power laws.
use timestep_precision::{
    cheapest, cheapest_markdown, Cheapest, MethodStart, Point, PointsFile, ReferenceSummary,
    ERROR_LEVELS,
};

fn point(method: &str, dt: f64, error: f64, seconds: f64) -> Point {
    Point {
        method: method.into(),
        dt,
        steps: 0,
        error: Some(error),
        energy_error: Some(0.0),
        seconds,
        diverged: false,
        resolved: true,
        rtol: None,
        atol: None,
        iterations: None,
    }
}

fn start(method: &str, points: usize) -> MethodStart {
    MethodStart {
        method: method.into(),
        stable_dt: "inf".into(),
        start_dt: 0.1,
        points,
        stopped_early: false,
    }
}

/// Three methods:
/// - `a`: diverged at 0.1 s, then errors 1e-1, 1e-3 (1 s, 2 s), then an unresolved 1e-5 (4 s).
/// - `b`: errors 1e-2, 1e-4 (0.5 s, 10 s), then an unresolved 1e-7 (20 s).
/// - `c`: error 8e-2 at 0.2 s, then a diverged run whose error, were it counted, would be 1e-9
///   at 0.3 s and win every level.
fn competing() -> PointsFile {
    let mut a0 = point("a", 0.1, 1e-9, 0.01);
    a0.diverged = true;
    a0.error = None;
    a0.energy_error = None;
    let mut a3 = point("a", 0.0125, 1e-5, 4.0);
    a3.resolved = false;
    let mut b2 = point("b", 0.025, 1e-7, 20.0);
    b2.resolved = false;
    let mut c1 = point("c", 0.05, 1e-9, 0.3);
    c1.diverged = true;
    PointsFile {
        scene: "synthetic".into(),
        scene_hash: "0".into(),
        t_end: 1.0,
        reference: ReferenceSummary {
            method: "rk4".into(),
            dt: 1e-4,
            steps: 10_000,
            check_dt: 5e-5,
            check_difference: 1e-7,
            resolved_error: 1e-5,
            halvings: 3,
            checks: vec![(5e-5, 1e-7)],
            description: "synthetic".into(),
        },
        budget: 60.0,
        repeats: 3,
        starts: vec![start("a", 4), start("b", 3), start("c", 2)],
        stopped_early: vec![],
        points: vec![
            a0,
            point("a", 0.05, 1e-1, 1.0),
            point("a", 0.025, 1e-3, 2.0),
            a3,
            point("b", 0.1, 1e-2, 0.5),
            point("b", 0.05, 1e-4, 10.0),
            b2,
            point("c", 0.1, 8e-2, 0.2),
            c1,
        ],
    }
}

fn close(a: f64, b: f64) -> bool {
    (a / b - 1.0).abs() < 1e-12
}

/// `(method, dt, seconds, interpolated)` of a cost, checked against the expected one.
fn assert_cost(c: &Cheapest, runner_up: bool, want: (&str, f64, f64, bool)) {
    let got = if runner_up {
        c.runner_up.as_ref().expect("a runner-up")
    } else {
        &c.best
    };
    let what = if runner_up { "runner-up" } else { "best" };
    assert_eq!(got.method, want.0, "{what} at {:e}: {c:?}", c.level);
    assert!(close(got.dt, want.1), "{what} dt at {:e}: {c:?}", c.level);
    assert!(
        close(got.seconds, want.2),
        "{what} s at {:e}: {c:?}",
        c.level
    );
    assert_eq!(got.interpolated, want.3, "{what} at {:e}: {c:?}", c.level);
}

#[test]
fn the_ranking_and_runner_up_per_level_skip_diverged_and_unresolved_points() {
    let rows = cheapest(&competing(), &ERROR_LEVELS);
    let levels: Vec<f64> = rows.iter().map(|r| r.level).collect();
    // 1e-5 and 1e-6: only unresolved or diverged points are below them.
    assert_eq!(levels, [1e-1, 1e-2, 1e-3, 1e-4]);
    // 1e-1: all three reach it (c 0.2 s, b 0.5 s, a 1 s): the runner-up is the second.
    assert_cost(&rows[0], false, ("c", 0.1, 0.2, false));
    assert_cost(&rows[0], true, ("b", 0.1, 0.5, false));
    // 1e-2: b's first point; a half way (in log) between 1e-1 and 1e-3; c's next is diverged.
    assert_cost(&rows[1], false, ("b", 0.1, 0.5, false));
    assert_cost(
        &rows[1],
        true,
        ("a", (0.05f64 * 0.025).sqrt(), 2f64.sqrt(), true),
    );
    // 1e-3: a's measured 2 s (s = 1) beats b half way between 0.5 s and 10 s (sqrt 5 s).
    assert_cost(&rows[2], false, ("a", 0.025, 2.0, true));
    assert_cost(
        &rows[2],
        true,
        ("b", (0.1f64 * 0.05).sqrt(), 5f64.sqrt(), true),
    );
    // 1e-4: only b; a's next point is unresolved, so a never gets there.
    assert_cost(&rows[3], false, ("b", 0.05, 10.0, true));
    assert!(rows[3].runner_up.is_none(), "{:?}", rows[3]);
}

#[test]
fn the_markdown_table_has_one_row_per_reached_level_and_names_the_missed_ones() {
    let md = cheapest_markdown(&competing());
    let rows: Vec<&str> = md.lines().filter(|l| l.starts_with("| 1e")).collect();
    assert_eq!(
        rows,
        [
            "| 1e-1 | `c` | 1.000e-1 | 2.000e-1 | `b` | 1.000e-1 | 5.000e-1 |",
            "| 1e-2 | `b` | 1.000e-1 | 5.000e-1 | `a` | 3.536e-2* | 1.414e0* |",
            "| 1e-3 | `a` | 2.500e-2* | 2.000e0* | `b` | 7.071e-2* | 2.236e0* |",
            "| 1e-4 | `b` | 5.000e-2* | 1.000e1* | - | - | - |",
        ]
    );
    assert!(
        md.contains("No method reached: 1e-5, 1e-6 m"),
        "missed levels not named:\n{md}"
    );
    assert!(md.contains("median of 3 timed run(s)"), "{md}");
}
