//! A line chart on its own: x(t) of the unit oscillator, exact (`cos t`, dashed reference)
//! beside forward Euler at dt = 0.1 s, whose amplitude grows by `sqrt(1 + dt^2)` a step (the
//! cross marks its last point). Writes the SVG and prints where its plot area and legend sit.
//!
//! `cargo run -p timestep-charts --example oscillator_lines -- [OUT.svg]`
use timestep_charts::{plot_lines, ChartLine, Family, Layout, LineChart, Look};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("oscillator-lines.svg"));
    let dt = 0.1;
    let (mut x, mut v) = (1.0f64, 0.0f64);
    let mut euler = vec![(0.0, x)];
    for k in 1..=100 {
        (x, v) = (x + dt * v, v - dt * x);
        euler.push((k as f64 * dt, x));
    }
    let last = *euler.last().expect("101 points");
    let chart = LineChart {
        title: "unit oscillator, x(t)".into(),
        x_desc: "t (s)".into(),
        y_desc: "x (m)".into(),
        lines: vec![
            ChartLine {
                name: "exact: cos t".into(),
                look: Look::new(0, Family::Explicit),
                points: (0..=100)
                    .map(|k| (k as f64 * dt, (k as f64 * dt).cos()))
                    .collect(),
                reference: true,
                mark: None,
            },
            ChartLine {
                name: "forward Euler, dt = 0.1 s".into(),
                look: Look::new(1, Family::Explicit),
                points: euler,
                reference: false,
                mark: Some(last),
            },
        ],
        x_range: None,
        y_range: None,
        size: (640, 400),
    };
    plot_lines(&path, &chart)?;
    let layout = Layout::read(&std::fs::read_to_string(&path)?);
    println!("wrote {}", path.display());
    println!("plot area {:?}", layout.plots);
    println!("legend {:?}", layout.legend);
    // Forward Euler's amplitude after 100 steps: sqrt(1 + dt^2)^100 = 1.01^50 = 1.645.
    println!(
        "forward Euler at t = 10 s: x = {:.4} m (|x, v| = {:.4} m)",
        last.1,
        x.hypot(v)
    );
    Ok(())
}
