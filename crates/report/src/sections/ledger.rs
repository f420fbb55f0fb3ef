//! The energy ledger on the chain and the cloth: damping work and numerical change over time.
use super::energy::{all_methods, energy_lines, energy_window};
use super::stable_dt::Limits;
use super::{scene, Context, Section};
use crate::html::{captioned_table, command, escape, figure, run_command};
use crate::numbers::{format_number, RoundOff, TableFormat};
use crate::runs::Trace;
use crate::ReportError;
use serde::Serialize;
use timestep_charts::{plot_lines, LineChart};

/// One method's totals.
#[derive(Debug, Clone, Serialize)]
pub struct LedgerRow {
    /// Method name.
    pub method: &'static str,
    /// `E(t_end) - E(0)` (J).
    pub energy_change: f64,
    /// `energy_physical_loss` (J).
    pub physical_loss: f64,
    /// `energy_numerical_change` (J).
    pub numerical_change: f64,
    /// First step that met the divergence rule.
    pub diverged_step: Option<usize>,
}

/// One scene's ledger.
#[derive(Debug, Clone, Serialize)]
pub struct SceneLedger {
    /// Scene name.
    pub scene: &'static str,
    /// The common step (s).
    pub dt: f64,
    /// Chart of the physical part.
    pub physical_chart: String,
    /// Chart of the numerical part.
    pub numerical_chart: String,
    /// Per method.
    pub rows: Vec<LedgerRow>,
}

fn scene_ledger(
    ctx: &Context,
    name: &'static str,
    limits: &Limits,
) -> Result<(SceneLedger, String), ReportError> {
    let s = scene(name)?;
    let se = limits
        .measured(name, "symplectic-euler")
        .and_then(|l| l.value())
        .filter(|v| *v > 0.0)
        .unwrap_or(1e-3);
    // Round the step to 3 digits so the command line reproduces it exactly.
    let dt = crate::numbers::round4(ctx.plan.ledger_fraction * se);
    let traces = all_methods(ctx, &s, dt, false)?;
    let physical_chart = format!("ledger-physical-{name}.svg");
    let numerical_chart = format!("ledger-numerical-{name}.svg");
    let physical: fn(&Trace) -> &[f64] = |t| &t.physical_loss;
    let numerical: fn(&Trace) -> &[f64] = |t| &t.numerical_change;
    for (file, what, pick) in [
        (&physical_chart, "energy taken by damping (J)", physical),
        (&numerical_chart, "numerical energy change (J)", numerical),
    ] {
        plot_lines(
            &ctx.file(file),
            &LineChart {
                title: format!("{name} at dt = {} s: {what}, cumulative", format_number(dt)),
                x_desc: "time t (s)".into(),
                y_desc: what.into(),
                lines: energy_lines(ctx, &traces, pick),
                x_range: Some((0.0, s.t_end)),
                y_range: Some(energy_window(&traces, pick)),
                size: (1100, 480),
            },
        )?;
    }
    let rows: Vec<LedgerRow> = traces
        .iter()
        .map(|t| LedgerRow {
            method: t.method,
            energy_change: t.summary.energy_final - t.summary.energy_initial,
            physical_loss: *t.physical_loss.last().unwrap_or(&0.0),
            numerical_change: *t.numerical_change.last().unwrap_or(&0.0),
            diverged_step: t.summary.diverged_step,
        })
        .collect();
    let ledger = SceneLedger {
        scene: name,
        dt,
        physical_chart,
        numerical_chart,
        rows,
    };
    let round_off = RoundOff {
        energy_scale: s.energy_scale(),
    };
    let html = ledger_html(ctx, &ledger, round_off);
    Ok((ledger, html))
}

/// One scene's part of the section: its two charts and its table of totals.
fn ledger_html(ctx: &Context, ledger: &SceneLedger, round_off: RoundOff) -> String {
    let (name, dt) = (ledger.scene, ledger.dt);
    let (physical_chart, numerical_chart) = (&ledger.physical_chart, &ledger.numerical_chart);
    let mut html = format!(
        "<h3><code>{name}</code> at dt = {} s ({} x symplectic Euler's measured limit)</h3>\n",
        format_number(dt),
        format_number(ctx.plan.ledger_fraction)
    );
    html.push_str(&figure(
        physical_chart,
        &format!("{name}: energy taken by the damping forces (J) against time (s)"),
    ));
    html.push_str(&figure(
        numerical_chart,
        &format!("{name}: energy change not explained by damping (J) against time (s)"),
    ));
    let energies = |r: &LedgerRow| {
        [r.energy_change, r.physical_loss, r.numerical_change].map(|x| round_off.apply(x))
    };
    let f = TableFormat::of(ledger.rows.iter().flat_map(energies));
    let cells: Vec<Vec<String>> = ledger
        .rows
        .iter()
        .map(|r| {
            let [change, physical, numerical] = energies(r).map(|x| f.text(x));
            vec![
                escape(r.method),
                change,
                physical,
                numerical,
                r.diverged_step.map_or("-".into(), |k| k.to_string()),
                run_command(name, r.method, dt),
            ]
        })
        .collect();
    html.push_str(&captioned_table(
        &round_off.caption(),
        &[
            "method",
            "energy change (J)",
            "energy_physical_loss (J)",
            "energy_numerical_change (J)",
            "diverged at step",
            "command",
        ],
        &cells,
    ));
    html
}

/// The ledger of every method on the chain and the cloth.
pub fn build(ctx: &Context, limits: &Limits) -> Result<(Vec<SceneLedger>, Section), ReportError> {
    let mut html = format!(
        "<p>{} For each, the change of total energy over each step, split in two: the work of the physical \
         damping forces (spring damping, drag; the integral of <code>F_damp . v</code> over the \
         step by a quadrature of the method's order: trapezoid for order &le; 2, endpoint \
         Hermite for RK4) and the rest, which the integrator removed (negative) or injected \
         (positive). <code>energy change = numerical change - physical loss</code>. \
         A good method for animation has a numerical part small beside the physical one. \
         Formulas: docs/report.md.</p>\n",
        ctx.fixed_step_methods()
    );
    let mut summary = Vec::new();
    for name in [ctx.plan.chain, ctx.plan.cloth] {
        let (s, h) = scene_ledger(ctx, name, limits)?;
        html.push_str(&h);
        summary.push(s);
    }
    html.push_str(&command("timestep run --scene SCENE --method METHOD --dt DT --json (fields energy_physical_loss, energy_numerical_change)"));
    Ok((
        summary,
        Section {
            id: "ledger",
            title: "Energy ledger: physical damping against numerical change".into(),
            html,
        },
    ))
}
