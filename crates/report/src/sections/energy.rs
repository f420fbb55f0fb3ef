//! Energy against time on `oscillator` and `pendulum`, and the phase portrait of `oscillator`.
use super::{scene, Context, Section};
use crate::html::{captioned_table, command, dt_flag, escape, figure, run_command, table};
use crate::numbers::{format_number, RoundOff, TableFormat};
use crate::runs::{trace, Trace};
use crate::ReportError;
use rayon::prelude::*;
use serde::Serialize;
use timestep_charts::{plot_lines, ChartLine, LineChart};
use timestep_scenes::Scene;

/// One run of the energy charts.
#[derive(Debug, Clone, Serialize)]
pub struct EnergyRun {
    /// Method name.
    pub method: &'static str,
    /// Energy at the start (J).
    pub energy_initial: f64,
    /// Energy at the end (J), of the last finite state.
    pub energy_final: f64,
    /// First step that met the divergence rule.
    pub diverged_step: Option<usize>,
}

/// One scene's energy chart.
#[derive(Debug, Clone, Serialize)]
pub struct EnergyChart {
    /// Scene name.
    pub scene: &'static str,
    /// The common step (s).
    pub dt: f64,
    /// Chart file.
    pub chart: String,
    /// Per method.
    pub runs: Vec<EnergyRun>,
}

/// One method's orbit on the phase portrait.
#[derive(Debug, Clone, Serialize)]
pub struct PhaseRun {
    /// Method name.
    pub method: &'static str,
    /// `sqrt(x^2 + v^2)` at t_end (exactly 1 on the exact circle).
    pub radius_final: f64,
}

/// The phase portrait's figures.
#[derive(Debug, Clone, Serialize)]
pub struct PhaseSummary {
    /// The step (s).
    pub dt: f64,
    /// Chart file.
    pub chart: &'static str,
    /// Per method.
    pub runs: Vec<PhaseRun>,
}

/// Every method on `scene` at `dt` to its t_end, in parallel (untimed).
pub fn all_methods(
    ctx: &Context,
    s: &Scene,
    dt: f64,
    keep: bool,
) -> Result<Vec<Trace>, ReportError> {
    let bar = ctx.progress.phase(
        &format!("runs on {} at dt {dt} s", s.name),
        ctx.methods.len(),
    );
    let traces: Result<Vec<Trace>, ReportError> = ctx
        .methods
        .par_iter()
        .map(|m| {
            let t = trace(s, m.as_ref(), dt, s.t_end, keep);
            bar.inc(1);
            t
        })
        .collect();
    bar.finish_and_clear();
    traces
}

/// The y window of an energy chart: the range of the runs that did not diverge, padded
/// (diverged runs leave it and are marked where they diverged).
pub fn energy_window(traces: &[Trace], values: impl Fn(&Trace) -> &[f64]) -> (f64, f64) {
    let stable: Vec<&Trace> = traces.iter().filter(|t| !t.summary.diverged()).collect();
    let pool: Vec<&Trace> = if stable.is_empty() {
        traces.iter().collect()
    } else {
        stable
    };
    let (lo, hi) = pool
        .iter()
        .flat_map(|t| values(t).iter().copied())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let span = (hi - lo).max(1e-9 * hi.abs().max(1.0));
    (lo - 0.3 * span, hi + 0.3 * span)
}

/// One line per method of `values` against time, marked at the divergence step.
pub fn energy_lines(
    ctx: &Context,
    traces: &[Trace],
    values: impl Fn(&Trace) -> &[f64],
) -> Vec<ChartLine> {
    traces
        .iter()
        .map(|t| {
            let v = values(t);
            let mark = t.summary.diverged_step.and_then(|k| {
                Some((
                    *t.times.get(k.min(t.times.len() - 1))?,
                    v[k.min(v.len() - 1)],
                ))
            });
            let name = match t.summary.diverged_step {
                Some(k) => format!("{} (diverged at step {k})", t.method),
                None => t.method.to_string(),
            };
            ChartLine {
                name,
                look: ctx.look(t.method),
                points: t.series(v),
                reference: false,
                mark,
            }
        })
        .collect()
}

fn energy_chart(
    ctx: &Context,
    name: &'static str,
    dt: f64,
) -> Result<(EnergyChart, Vec<Trace>), ReportError> {
    let s = scene(name)?;
    let traces = all_methods(ctx, &s, dt, name == "oscillator")?;
    let file = format!("energy-{name}.svg");
    let chart = LineChart {
        title: format!(
            "{name}: total energy, every method at dt = {} s",
            format_number(dt)
        ),
        x_desc: "time t (s)".into(),
        y_desc: "total energy E (J)".into(),
        lines: energy_lines(ctx, &traces, |t| &t.energies),
        x_range: Some((0.0, s.t_end)),
        y_range: Some(energy_window(&traces, |t| &t.energies)),
        size: (1100, 560),
    };
    plot_lines(&ctx.file(&file), &chart)?;
    let runs = traces
        .iter()
        .map(|t| EnergyRun {
            method: t.method,
            energy_initial: t.summary.energy_initial,
            energy_final: t.summary.energy_final,
            diverged_step: t.summary.diverged_step,
        })
        .collect();
    Ok((
        EnergyChart {
            scene: name,
            dt,
            chart: file,
            runs,
        },
        traces,
    ))
}

/// Energy charts of both scenes, then the phase portrait from the oscillator runs.
pub fn build(ctx: &Context) -> Result<(Vec<EnergyChart>, PhaseSummary, [Section; 2]), ReportError> {
    let (osc, osc_traces) = energy_chart(ctx, "oscillator", ctx.plan.oscillator_dt)?;
    let (pen, _) = energy_chart(ctx, "pendulum", ctx.plan.pendulum_dt)?;
    let energy = energy_section(ctx, [&osc, &pen])?;
    // Phase portrait: particle 1's (x, v_x) on the oscillator, beside the exact unit circle.
    let mut lines = Vec::new();
    let mut runs = Vec::new();
    let mut extent = 1.0f64;
    for t in &osc_traces {
        let points: Vec<(f64, f64)> = t.states.iter().map(|s| (s.x[3], s.v[3])).collect();
        if let Some(&(x, v)) = points.last() {
            runs.push(PhaseRun {
                method: t.method,
                radius_final: (x * x + v * v).sqrt(),
            });
        }
        extent = extent.max(
            points
                .iter()
                .map(|p| p.0.abs().max(p.1.abs()))
                .fold(0.0, f64::max),
        );
        lines.push(ChartLine {
            name: t.method.to_string(),
            look: ctx.look(t.method),
            points,
            reference: false,
            mark: None,
        });
    }
    let circle: Vec<(f64, f64)> = (0..=256)
        .map(|k| {
            let a = k as f64 / 256.0 * std::f64::consts::TAU;
            (a.cos(), -a.sin())
        })
        .collect();
    lines.push(ChartLine {
        name: "exact: x = cos t, v = -sin t".into(),
        look: ctx.look("exact"),
        points: circle,
        reference: true,
        mark: None,
    });
    let e = 1.05 * extent.min(3.0);
    let chart_file = "phase-oscillator.svg";
    plot_lines(
        &ctx.file(chart_file),
        &LineChart {
            title: format!(
                "oscillator: phase portrait of p1, every method at dt = {} s, 0 <= t <= 10 s",
                format_number(osc.dt)
            ),
            x_desc: "position x (m)".into(),
            y_desc: "velocity v (m/s)".into(),
            lines,
            x_range: Some((-e, e)),
            y_range: Some((-e, e)),
            size: (1000, 720),
        },
    )?;
    let phase = phase_section(ctx, osc.dt, chart_file, &runs);
    Ok((
        vec![osc, pen],
        PhaseSummary {
            dt: ctx.plan.oscillator_dt,
            chart: chart_file,
            runs,
        },
        [energy, phase],
    ))
}

/// The energy section: each scene's chart and its table of energies per method.
fn energy_section(ctx: &Context, charts: [&EnergyChart; 2]) -> Result<Section, ReportError> {
    let mut html = format!(
        "<p>{} Total energy against time for each of them at one common dt. Undamped scenes \
         keep their energy exactly, so every change is the integrator's: forward Euler \
         grows it (by <code>1 + (w dt)^2</code> per step on the oscillator), backward Euler \
         and BDF2 damp it, the symplectic methods (symplectic Euler, velocity Verlet) and \
         implicit midpoint keep it within a bounded oscillation. A cross marks the step \
         where a run met the divergence rule (energy above 10 energy scales, or non-finite).</p>\n",
        ctx.fixed_step_methods()
    );
    for c in charts {
        html.push_str(&figure(
            &c.chart,
            &format!(
                "{}: total energy (J) against time (s), dt = {} s",
                c.scene,
                format_number(c.dt)
            ),
        ));
        let round_off = RoundOff {
            energy_scale: scene(c.scene)?.energy_scale(),
        };
        let energy = |x: f64| round_off.apply(x);
        let f = TableFormat::of(
            c.runs
                .iter()
                .flat_map(|r| [energy(r.energy_initial), energy(r.energy_final)]),
        );
        let rows: Vec<Vec<String>> = c
            .runs
            .iter()
            .map(|r| {
                vec![
                    escape(r.method),
                    f.text(energy(r.energy_initial)),
                    f.text(energy(r.energy_final)),
                    r.diverged_step.map_or("-".into(), |k| k.to_string()),
                    run_command(c.scene, r.method, ctx.plan_dt(c.scene)),
                ]
            })
            .collect();
        html.push_str(&captioned_table(
            &round_off.caption(),
            &[
                "method",
                "energy at t = 0 (J)",
                "energy at t_end (J)",
                "diverged at step",
                "command",
            ],
            &rows,
        ));
    }
    Ok(Section {
        id: "energy",
        title: "Energy against time".into(),
        html,
    })
}

/// The phase-portrait section: its chart at `dt` (s) and the final radius per method.
fn phase_section(ctx: &Context, dt: f64, chart_file: &str, runs: &[PhaseRun]) -> Section {
    let mut html = format!(
        "<p>Position against velocity of the oscillator's free particle for every method at \
         dt = {} s over 10 s, beside the exact circle of radius 1 (dashed): forward Euler \
         spirals out, backward Euler spirals in, symplectic Euler and velocity Verlet stay on \
         a closed curve near the circle. The table gives the radius <code>sqrt(x^2 + v^2)</code> \
         at t = 10 s (exact: 1).</p>\n",
        format_number(dt)
    );
    html.push_str(&figure(
        chart_file,
        "oscillator: velocity v (m/s) against position x (m)",
    ));
    let f = TableFormat::of(runs.iter().map(|r| r.radius_final));
    let rows: Vec<Vec<String>> = runs
        .iter()
        .map(|r| vec![escape(r.method), f.text(r.radius_final)])
        .collect();
    html.push_str(&table(&["method", "radius at t = 10 s (m)"], &rows));
    html.push_str(&command(&format!(
        "timestep run --scene oscillator --method METHOD --dt {} --out phase.csv",
        dt_flag(ctx.plan.oscillator_dt)
    )));
    Section {
        id: "phase-portrait",
        title: "Phase portrait of the oscillator".into(),
        html,
    }
}

impl Context<'_> {
    fn plan_dt(&self, scene: &str) -> f64 {
        if scene == "oscillator" {
            self.plan.oscillator_dt
        } else {
            self.plan.pendulum_dt
        }
    }
}
