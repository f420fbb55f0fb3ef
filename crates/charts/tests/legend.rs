//! The legend of every chart kind lies beside the plot, never over it; identical curves say
//! which hides which; a reference line is dashed in its own colour.
use std::path::PathBuf;
use timestep_charts::{
    plot_lines, plot_log_log, plot_regions, ChartLine, Family, Layout, LineChart, LogLogChart,
    LogLogSeries, Look, RegionFigure, RegionLayer, RegionPanel, RegionSide, REFERENCE,
};

fn path(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("timestep-charts-legend-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn circle(r: f64) -> Vec<(f64, f64)> {
    (0..=200)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 200.0;
            (r * a.cos(), r * a.sin())
        })
        .collect()
}

fn line(name: &str, color: usize, points: Vec<(f64, f64)>, reference: bool) -> ChartLine {
    ChartLine {
        name: name.into(),
        look: Look::new(color, Family::Explicit),
        points,
        reference,
        mark: None,
    }
}

fn lines_chart(lines: Vec<ChartLine>) -> LineChart {
    LineChart {
        title: "phase portrait".into(),
        x_desc: "x (m)".into(),
        y_desc: "v (m/s)".into(),
        lines,
        x_range: Some((-1.5, 1.5)),
        y_range: Some((-1.5, 1.5)),
        size: (900, 640),
    }
}

fn assert_legend_beside_plots(svg: &str, what: &str) {
    let layout = Layout::read(svg);
    let legend = layout
        .legend
        .unwrap_or_else(|| panic!("{what}: no legend recorded"));
    assert!(!layout.plots.is_empty(), "{what}: no plot area recorded");
    for p in &layout.plots {
        assert!(
            !legend.overlaps(p),
            "{what}: legend {legend:?} overlaps {p:?}"
        );
    }
}

#[test]
fn every_chart_kind_keeps_its_legend_off_the_plot() {
    let file = path("lines.svg");
    let chart = lines_chart(vec![
        line("a", 0, circle(1.0), false),
        line("b", 1, circle(0.5), false),
    ]);
    plot_lines(&file, &chart).unwrap();
    assert_legend_beside_plots(&std::fs::read_to_string(&file).unwrap(), "lines");

    let file = path("log-log.svg");
    let chart = LogLogChart {
        title: "error".into(),
        x_desc: "dt (s)".into(),
        y_desc: "error (m)".into(),
        series: vec![LogLogSeries {
            name: "first order".into(),
            look: Look::new(0, Family::Explicit),
            points: (1..6).map(|k| (1.0 / k as f64, 1.0 / k as f64)).collect(),
        }],
        flagged: Vec::new(),
        floor: None,
        note: String::new(),
    };
    plot_log_log(&file, &chart).unwrap();
    assert_legend_beside_plots(&std::fs::read_to_string(&file).unwrap(), "log-log");

    let file = path("regions.svg");
    let panel = |legend| RegionPanel {
        title: "|R(z)| <= 1".into(),
        x_desc: "Re z".into(),
        y_desc: "Im z".into(),
        x: (-3.0, 1.0),
        y: (-2.0, 2.0),
        layers: vec![RegionLayer {
            name: "forward-euler".into(),
            look: Look::new(0, Family::Explicit),
            cells: None,
            boundary: vec![circle(1.0)],
            stable_ticks: Vec::new(),
        }],
        legend,
    };
    let figure = RegionFigure {
        size: (1200, 500),
        left: RegionSide::Panel(panel(true)),
        right: RegionSide::Panel(panel(true)),
    };
    plot_regions(&file, &figure).unwrap();
    let svg = std::fs::read_to_string(&file).unwrap();
    assert_legend_beside_plots(&svg, "regions");
    assert_eq!(Layout::read(&svg).plots.len(), 2);
}

#[test]
fn a_curve_hidden_under_an_identical_one_says_so_in_the_legend() {
    let file = path("hidden.svg");
    let chart = lines_chart(vec![
        line("heun", 2, circle(1.0), false),
        line("midpoint", 3, circle(1.0), false),
        line("forward-euler", 0, circle(1.2), false),
    ]);
    plot_lines(&file, &chart).unwrap();
    let svg = std::fs::read_to_string(&file).unwrap();
    assert_eq!(svg.matches("hidden under").count(), 1, "{svg}");
    assert!(svg.contains("hidden under midpoint"));
}

#[test]
fn runs_that_leave_the_window_together_are_hidden_as_drawn() {
    // Two runs on the same circle that blow up at the same step, to different values far
    // outside the window (as heun and midpoint on the chain ledger): what is drawn is one
    // line, so the first says it is under the second; a third leaves a step later and is seen.
    let diverging = |after: f64, from: usize| -> Vec<(f64, f64)> {
        let mut c = circle(1.0);
        for (k, p) in c.iter_mut().enumerate().skip(from) {
            p.1 = after * (k - from + 1) as f64;
        }
        c
    };
    let file = path("hidden-diverged.svg");
    let chart = lines_chart(vec![
        line("heun", 2, diverging(1e3, 150), false),
        line("midpoint", 3, diverging(1e9, 150), false),
        line("forward-euler", 0, diverging(1e3, 151), false),
    ]);
    plot_lines(&file, &chart).unwrap();
    let svg = std::fs::read_to_string(&file).unwrap();
    assert_eq!(svg.matches("hidden under").count(), 1, "{svg}");
    assert!(svg.contains("hidden under midpoint"), "{svg}");
}

#[test]
fn a_reference_line_is_dashed_in_the_reference_colour() {
    let file = path("reference.svg");
    let chart = lines_chart(vec![
        line("orbit", 7, circle(0.5), false),
        line("exact", 0, circle(1.0), true),
    ]);
    plot_lines(&file, &chart).unwrap();
    let svg = std::fs::read_to_string(&file).unwrap();
    let (r, g, b) = REFERENCE;
    let stroke = format!("stroke=\"#{r:02X}{g:02X}{b:02X}\"");
    // Dashes: many short pieces (the circle is about 1100 px around, a dash 10 px).
    let pieces: Vec<&str> = svg.lines().filter(|l| l.contains(&stroke)).collect();
    assert!(
        pieces.len() > 40,
        "{} pieces in the reference colour",
        pieces.len()
    );
    for p in pieces.iter().filter(|p| p.contains("points=")) {
        let pts: Vec<(f64, f64)> = p
            .split("points=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .split_whitespace()
            .map(|xy| {
                let (x, y) = xy.split_once(',').unwrap();
                (x.parse().unwrap(), y.parse().unwrap())
            })
            .collect();
        let length: f64 = pts
            .windows(2)
            .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
            .sum();
        assert!(length <= 14.0, "a reference piece {length} px long: {p}");
    }
}
