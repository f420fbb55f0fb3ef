//! Each chart kind, drawn from fixed inputs, is byte-identical to its committed SVG (the
//! charts moved out of timestep-stability without changing a byte: `.ci/charts-identical`
//! checks the real charts, this the kinds it does not cover). After an intended change of
//! style, `TIMESTEP_BLESS=1 cargo test -p timestep-charts --test golden` rewrites the files.
use std::path::PathBuf;
use timestep_charts::{
    plot_lines, plot_log_log, plot_regions, ChartLine, Edge, Family, FlaggedPoint, LineChart,
    LogLogChart, LogLogSeries, Look, RegionFigure, RegionLayer, RegionPanel, RegionSide,
};

fn check(name: &str, draw: impl Fn(&std::path::Path)) {
    let dir = std::env::temp_dir().join(format!("timestep-charts-golden-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let drawn = dir.join(name);
    draw(&drawn);
    let golden = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name);
    let svg = std::fs::read_to_string(&drawn).unwrap();
    if std::env::var_os("TIMESTEP_BLESS").is_some() {
        std::fs::write(&golden, &svg).unwrap();
    }
    let expected = std::fs::read_to_string(&golden).unwrap();
    assert!(svg == expected, "{name} differs from {}", golden.display());
}

#[test]
fn a_line_chart_with_a_reference_a_mark_and_a_break_is_unchanged() {
    let wave = |phase: f64| (0..=60).map(move |i| (0.1 * i as f64, (0.1 * i as f64 + phase).sin()));
    let mut broken: Vec<(f64, f64)> = wave(0.5).collect();
    broken[30].1 = f64::NAN;
    let chart = LineChart {
        title: "energy against time".into(),
        x_desc: "t (s)".into(),
        y_desc: "E (J)".into(),
        lines: vec![
            ChartLine {
                name: "exact".into(),
                look: Look::new(0, Family::Explicit),
                points: wave(0.0).collect(),
                reference: true,
                mark: None,
            },
            ChartLine {
                name: "broken".into(),
                look: Look::new(3, Family::Explicit),
                points: broken,
                reference: false,
                mark: Some((5.0, 2.0)),
            },
        ],
        x_range: None,
        y_range: Some((-1.2, 1.2)),
        size: (640, 400),
    };
    check("lines.svg", |path| plot_lines(path, &chart).unwrap());
}

#[test]
fn a_log_log_chart_with_flags_and_a_floor_is_unchanged() {
    let chart = LogLogChart {
        title: "error against dt".into(),
        x_desc: "dt (s)".into(),
        y_desc: "error (m)".into(),
        series: vec![
            LogLogSeries {
                name: "first order".into(),
                look: Look::new(0, Family::Explicit),
                points: (0..6)
                    .map(|k| (0.1 / 2f64.powi(k), 0.1 / 2f64.powi(k)))
                    .collect(),
            },
            LogLogSeries {
                name: "fourth order".into(),
                look: Look::new(0, Family::Explicit),
                points: (0..6)
                    .map(|k| (0.1 / 2f64.powi(k), 0.1 / 16f64.powi(k)))
                    .collect(),
            },
        ],
        flagged: vec![
            FlaggedPoint {
                series: 0,
                x: 0.2,
                edge: Edge::Top,
            },
            FlaggedPoint {
                series: 1,
                x: 0.003,
                edge: Edge::Bottom,
            },
        ],
        floor: Some((1e-6, "reference resolves 1.0e-6 m".into())),
        note: "x on the top edge: diverged; triangle on the bottom edge: unresolved".into(),
    };
    check("log-log.svg", |path| plot_log_log(path, &chart).unwrap());
}

#[test]
fn a_region_figure_with_a_shaded_panel_and_a_message_is_unchanged() {
    let circle: Vec<(f64, f64)> = (0..=40)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 40.0;
            (-1.0 + a.cos(), a.sin())
        })
        .collect();
    let panel = RegionPanel {
        title: "|R(z)| <= 1".into(),
        x_desc: "Re z".into(),
        y_desc: "Im z".into(),
        x: (-3.0, 1.0),
        y: (-2.0, 2.0),
        layers: vec![RegionLayer {
            name: "forward-euler".into(),
            look: Look::new(0, Family::Explicit),
            cells: Some(vec![[(-2.0, -0.5), (0.0, 0.5)], [(-1.5, 0.5), (-0.5, 0.9)]]),
            boundary: vec![circle],
            stable_ticks: vec![[(-1.0, 1.0), (-1.0, 0.8)], [(0.0, 0.0), (-0.2, 0.0)]],
        }],
        legend: true,
    };
    let figure = RegionFigure {
        size: (1000, 460),
        left: RegionSide::Panel(panel),
        right: RegionSide::Message("partitioned, no first-order form".into()),
    };
    check("regions.svg", |path| plot_regions(path, &figure).unwrap());
}
