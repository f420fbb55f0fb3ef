//! Sweeps: observed orders on `oscillator`, the reference check, diverged points, the budget,
//! and the output files (points.json round-trips, every SVG parses as XML).
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use timestep_integrators::{by_name, registry, Integrator};
use timestep_precision::{
    sweep, work_precision_chart, write_outputs, Edge, PointsFile, PrecisionError, SweepOptions,
    WorkPrecision, OUTPUT_FILES,
};
use timestep_scenes::builtin;
use timestep_stability::{dt_limits, MeasureOptions};

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Least-squares slope of ln error against ln dt.
fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (xs, ys): (Vec<f64>, Vec<f64>) = points.iter().map(|(d, e)| (d.ln(), e.ln())).unzip();
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

fn oscillator_sweep() -> WorkPrecision {
    let scene = builtin("oscillator").unwrap();
    let opts = SweepOptions {
        dts: Some((4..=8).map(|p| 2f64.powi(-p)).collect()),
        repeats: 1,
        ..SweepOptions::default()
    };
    sweep(&scene, &registry(), &opts).unwrap()
}

#[test]
fn oscillator_slopes_match_each_order_and_the_reference_check_holds() {
    let wp = oscillator_sweep();
    let smallest = wp
        .points
        .iter()
        .filter_map(|p| p.plotted_error())
        .fold(f64::INFINITY, f64::min);
    // The check: dt_ref vs dt_ref/2 differ by at most 1% of the smallest plotted error.
    assert!(
        wp.reference.check_difference <= 0.01 * smallest,
        "check {} vs smallest plotted error {smallest}",
        wp.reference.check_difference
    );
    assert!(wp.points.iter().all(|p| !p.diverged && p.resolved));
    for method in registry() {
        let name = method.info().name;
        let pts: Vec<(f64, f64)> = wp
            .method_points(name)
            .map(|p| (p.dt, p.error.unwrap()))
            .collect();
        assert_eq!(pts.len(), 5, "{name}");
        let s = slope(&pts);
        let order = f64::from(method.order());
        assert!(
            (s - order).abs() <= 0.15,
            "{name}: slope {s}, order {order}"
        );
    }
}

#[test]
fn points_json_round_trips_and_every_svg_parses() {
    let wp = oscillator_sweep();
    let file = wp.points_file();
    assert_eq!(PointsFile::from_json(&file.to_json()).unwrap(), file);
    let dir = temp_dir("sweep-outputs");
    let paths = write_outputs(&wp, &dir).unwrap();
    assert_eq!(paths.len(), OUTPUT_FILES.len());
    let read = std::fs::read_to_string(dir.join("points.json")).unwrap();
    let parsed = PointsFile::from_json(&read).unwrap();
    assert_eq!(parsed, file);
    assert_eq!(parsed.points.len(), 5 * registry().len());
    let row = serde_json::to_value(&parsed.points[0]).unwrap();
    for key in [
        "method",
        "dt",
        "steps",
        "error",
        "energy_error",
        "seconds",
        "diverged",
    ] {
        assert!(row.get(key).is_some(), "points.json rows lack {key}");
    }
    for svg in ["work-precision.svg", "error-vs-dt.svg"] {
        let text = std::fs::read_to_string(dir.join(svg)).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{svg}: {e}"));
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        // One marker per point: 60 points, none flagged; a family's marker is a circle
        // (explicit) or a polygon (the others: squares, diamonds, triangles, stars).
        let markers = doc
            .descendants()
            .filter(|n| n.has_tag_name("circle") || n.has_tag_name("polygon"))
            .count();
        assert!(markers >= 60, "{svg}: {markers} markers");
        assert!(
            text.contains("rk4") && text.contains("(m)"),
            "{svg}: legend or axis unit"
        );
    }
    let md = std::fs::read_to_string(dir.join("cheapest.md")).unwrap();
    assert!(
        md.contains("| 1e-6 |") && md.contains("interpolated in log-log"),
        "{md}"
    );
}

#[test]
fn diverged_forward_euler_points_are_flagged_not_plotted() {
    // Undamped and stiff (w = 100 rad/s): forward Euler's limit is 0, so it starts at 1/30 s.
    let scene = builtin("pendulum").unwrap();
    let methods: Vec<Box<dyn Integrator>> = vec![
        by_name("forward-euler").unwrap(),
        by_name("symplectic-euler").unwrap(),
    ];
    let opts = SweepOptions {
        t_end: Some(0.5),
        repeats: 1,
        points: 4,
        ..SweepOptions::default()
    };
    let wp = sweep(&scene, &methods, &opts).unwrap();
    // The sweep starts where `dt-limit` says: 0.9 x the measured limit, capped at 1/30 s.
    let limits = dt_limits(&scene, &methods, &MeasureOptions::default(), &|_, _| {}).unwrap();
    let se_limit = limits.methods[1].dt_measured.value().unwrap();
    assert_eq!(wp.starts[1].start_dt, (0.9 * se_limit).min(1.0 / 30.0));
    assert_eq!(wp.starts[0].stable_dt, "0");
    assert_eq!(wp.starts[0].start_dt, 1.0 / 30.0);

    let fe: Vec<_> = wp.method_points("forward-euler").collect();
    assert_eq!(fe.len(), 4);
    let diverged: Vec<_> = fe.iter().filter(|p| p.diverged).collect();
    assert!(
        !diverged.is_empty(),
        "forward Euler should diverge on pendulum"
    );
    assert!(diverged
        .iter()
        .all(|p| p.error.is_none() && p.energy_error.is_none()));
    assert!(wp.method_points("symplectic-euler").all(|p| !p.diverged));

    let chart = work_precision_chart(&wp.points_file());
    let fe_line = &chart.series[0].points;
    for p in &diverged {
        assert!(
            fe_line.iter().all(|&(x, _)| x != p.seconds),
            "diverged point plotted"
        );
        assert!(chart
            .flagged
            .iter()
            .any(|f| f.series == 0 && f.x == p.seconds && f.edge == Edge::Top));
    }
    let dir = temp_dir("sweep-diverged");
    write_outputs(&wp, &dir).unwrap();
    let json = std::fs::read_to_string(dir.join("points.json")).unwrap();
    let parsed: serde_json::Value = serde_json::from_str(&json).unwrap();
    let flagged = parsed["points"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["diverged"] == true && p["error"].is_null())
        .count();
    assert_eq!(flagged, diverged.len());
    let svg = std::fs::read_to_string(dir.join("work-precision.svg")).unwrap();
    roxmltree::Document::parse(&svg).unwrap();
}

#[test]
fn a_run_over_the_budget_stops_its_method_early() {
    let scene = builtin("oscillator").unwrap();
    let methods: Vec<Box<dyn Integrator>> = vec![by_name("heun").unwrap()];
    let opts = SweepOptions {
        dts: Some(vec![0.1, 0.05, 0.025]),
        budget: 1e-9,
        repeats: 1,
        ..SweepOptions::default()
    };
    let wp = sweep(&scene, &methods, &opts).unwrap();
    assert_eq!(wp.points.len(), 1);
    assert_eq!(wp.stopped_early, vec!["heun".to_string()]);
    assert!(wp.starts[0].stopped_early);
}

#[test]
fn bad_options_are_typed_errors_before_any_run() {
    let scene = builtin("oscillator").unwrap();
    for (opts, name) in [
        (
            SweepOptions {
                budget: 0.0,
                ..SweepOptions::default()
            },
            "budget",
        ),
        (
            SweepOptions {
                repeats: 0,
                ..SweepOptions::default()
            },
            "repeats",
        ),
        (
            SweepOptions {
                t_end: Some(-1.0),
                ..SweepOptions::default()
            },
            "t_end",
        ),
    ] {
        match sweep(&scene, &registry(), &opts) {
            Err(e @ PrecisionError::InvalidOption { .. }) => {
                assert!(e.to_string().starts_with(name), "{e}")
            }
            other => panic!("{name}: expected InvalidOption, got {other:?}"),
        }
    }
}

#[test]
fn pairs_join_as_tolerance_sweeps_whose_error_falls_with_the_tolerance() {
    let scene = builtin("damped-oscillator").unwrap();
    let rk4 = by_name("rk4").unwrap();
    let opts = SweepOptions {
        dts: Some(vec![1.0 / 16.0]),
        repeats: 1,
        pairs: vec!["dopri5".into(), "tsit5".into(), "bs3".into()],
        tolerances: vec![1e-4, 1e-5, 1e-6, 1e-7],
        ..SweepOptions::default()
    };
    let wp = sweep(&scene, std::slice::from_ref(&rk4), &opts).unwrap();
    let fixed: Vec<_> = wp.method_points("rk4").collect();
    assert_eq!(fixed.len(), 1);
    assert_eq!((fixed[0].rtol, fixed[0].atol), (None, None));
    for name in ["dopri5", "tsit5", "bs3"] {
        let pts: Vec<_> = wp.method_points(name).collect();
        assert_eq!(pts.len(), 4, "{name}");
        for (p, tol) in pts.iter().zip([1e-4, 1e-5, 1e-6, 1e-7]) {
            assert_eq!((p.rtol, p.atol), (Some(tol), Some(tol)), "{name}");
            assert!(!p.diverged && p.resolved, "{name}: {p:?}");
            // dt is the mean accepted step.
            assert!(
                (p.dt * p.steps as f64 - wp.t_end).abs() < 1e-9,
                "{name}: {p:?}"
            );
        }
        // Global error ~ tol^1 (local extrapolation, docs/methods.md).
        let s = slope(
            &pts.iter()
                .map(|p| (p.rtol.unwrap(), p.error.unwrap()))
                .collect::<Vec<_>>(),
        );
        assert!((0.8..1.2).contains(&s), "{name}: error ~ tol^{s}");
        let start = wp.starts.iter().find(|s| s.method == name).unwrap();
        assert_eq!((start.stable_dt.as_str(), start.points), ("tolerance", 4));
    }
    // points.json keeps every field and adds rtol/atol; a file without them still parses.
    let json = wp.points_file().to_json();
    let back = PointsFile::from_json(&json).unwrap();
    assert_eq!(back.points, wp.points);
    let mut old: serde_json::Value = serde_json::from_str(&json).unwrap();
    for p in old["points"].as_array_mut().unwrap() {
        let p = p.as_object_mut().unwrap();
        assert!(p.remove("rtol").is_some() && p.remove("atol").is_some());
    }
    let old_file = PointsFile::from_json(&old.to_string()).unwrap();
    assert_eq!(old_file.points.len(), wp.points.len());
    assert!(old_file.points.iter().all(|p| p.rtol.is_none()));
    // An unknown pair is refused before any run.
    let bad = SweepOptions {
        pairs: vec!["rk4".into()],
        ..opts
    };
    assert!(matches!(
        sweep(&scene, &[], &bad),
        Err(PrecisionError::InvalidOption {
            option: "pairs",
            ..
        })
    ));
}

#[test]
fn position_based_methods_start_at_one_frame_and_projective_dynamics_sweeps_its_iterations() {
    let scene = builtin("cloth-4").unwrap();
    let opts = SweepOptions {
        repeats: 1,
        points: 3,
        ..SweepOptions::default()
    };
    let methods: Vec<Box<dyn Integrator>> = vec![
        by_name("xpbd").unwrap(),
        by_name("projective-dynamics").unwrap(),
    ];
    let wp = sweep(&scene, &methods, &opts).unwrap();
    let frame = timestep_precision::ITERATING_START_DT;
    assert_eq!(frame, 1.0 / 60.0);
    for name in ["xpbd", "projective-dynamics"] {
        let dts: Vec<f64> = wp.method_points(name).map(|p| p.dt).collect();
        assert_eq!(dts, vec![frame, frame / 2.0, frame / 4.0], "{name}");
    }
    let by_iterations: Vec<(f64, Option<usize>)> = wp
        .method_points("projective-dynamics by iterations")
        .map(|p| (p.dt, p.iterations))
        .collect();
    let expected: Vec<(f64, Option<usize>)> = timestep_precision::ITERATION_SWEEP
        .iter()
        .map(|&k| (frame, Some(k)))
        .collect();
    assert_eq!(by_iterations, expected);
    assert!(wp.method_points("xpbd").all(|p| p.iterations.is_none()));
}

/// Symplectic Euler that counts the runs it starts (one `init` a run).
struct CountedRuns(Arc<AtomicUsize>);

impl Integrator for CountedRuns {
    fn info(&self) -> timestep_integrators::MethodInfo {
        timestep_integrators::SymplecticEuler.info()
    }

    fn init(
        &self,
        system: &timestep_model::System,
    ) -> Result<Box<dyn timestep_integrators::Stepper>, timestep_integrators::IntegratorError> {
        self.0.fetch_add(1, Ordering::Relaxed);
        timestep_integrators::SymplecticEuler.init(system)
    }
}

/// `slow_run` (the report's `REPORT_SLOW_RUN`, docs/report.md): a point whose first run takes
/// longer is timed by that run alone; a quicker one runs `repeats` more times.
#[test]
fn a_run_over_slow_run_is_timed_by_the_run_that_gives_its_error() {
    let scene = builtin("chain-4").unwrap();
    for (slow_run, runs_a_point) in [(1e9, 2), (1e-12, 1)] {
        let runs = Arc::new(AtomicUsize::new(0));
        let counted: Box<dyn Integrator> = Box::new(CountedRuns(Arc::clone(&runs)));
        let opts = SweepOptions {
            t_end: Some(0.2),
            dts: Some(vec![1e-3, 5e-4]),
            repeats: 1,
            slow_run,
            ..SweepOptions::default()
        };
        let wp = sweep(&scene, std::slice::from_ref(&counted), &opts).unwrap();
        let points = wp.method_points("symplectic-euler").count();
        assert_eq!(points, 2, "both dts measured");
        let runs = runs.load(Ordering::Relaxed);
        assert_eq!(runs, runs_a_point * points, "slow_run {slow_run}");
    }
}
