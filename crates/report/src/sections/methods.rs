//! The methods table: name, order, kind, per-step cost, stable dt on the cloth.
use super::stable_dt::Limits;
use super::{scene, Context, Section};
use crate::html::{command, escape, table};
use crate::numbers::{format_number, LimitValue, TableFormat};
use crate::ReportError;
use serde::Serialize;
use std::time::Instant;
use timestep_integrators::Integrator;
use timestep_scenes::Scene;

/// One row of the methods table.
#[derive(Debug, Clone, Serialize)]
pub struct MethodRow {
    /// CLI name.
    pub method: &'static str,
    /// Order of accuracy.
    pub order: u32,
    /// explicit, symplectic or implicit.
    pub kind: &'static str,
    /// Median wall time of one step on the cost scene (s).
    pub step_seconds: f64,
    /// Measured stable dt on the cloth scene (s).
    pub stable_dt: LimitValue,
}

/// The table's figures.
#[derive(Debug, Clone, Serialize)]
pub struct MethodsSummary {
    /// Scene the step cost is timed on.
    pub cost_scene: &'static str,
    /// Step (s) of the timed steps.
    pub cost_dt: f64,
    /// Timed steps per method.
    pub cost_steps: usize,
    /// Scene of the stable dt column.
    pub stable_scene: &'static str,
    /// One row per method.
    pub rows: Vec<MethodRow>,
}

/// Time the steps, one method at a time (never two timed runs at once).
pub fn build(ctx: &Context, limits: &Limits) -> Result<(MethodsSummary, Section), ReportError> {
    let plan = ctx.plan;
    let s = scene(plan.cost_scene)?;
    let bar = ctx
        .progress
        .phase("per-step cost (timed, one at a time)", ctx.methods.len());
    let pairs = timestep_integrators::embedded_pairs();
    let all: Vec<&dyn Integrator> = ctx
        .methods
        .iter()
        .map(|m| m.as_ref())
        .chain(pairs.iter().map(|p| p as &dyn Integrator))
        .collect();
    let mut rows = Vec::new();
    for &m in &all {
        let step_seconds = median_step_seconds(ctx, m, &s)?;
        let info = m.info();
        rows.push(MethodRow {
            method: info.name,
            order: info.order,
            kind: info.kind.as_str(),
            step_seconds,
            stable_dt: limits
                .measured(plan.cloth, info.name)
                .map(LimitValue::from)
                .unwrap_or(LimitValue::Text("n/a")),
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    let html = methods_html(ctx, &all, &rows);
    Ok((
        MethodsSummary {
            cost_scene: plan.cost_scene,
            cost_dt: plan.cost_dt,
            cost_steps: plan.cost_steps,
            stable_scene: plan.cloth,
            rows,
        },
        Section {
            id: "methods",
            title: "Methods".into(),
            html,
        },
    ))
}

/// Median wall time (s) of one step of `m` on `s` at the plan's cost dt, over the plan's
/// cost steps from the initial state (fewer if a step fails).
fn median_step_seconds(ctx: &Context, m: &dyn Integrator, s: &Scene) -> Result<f64, ReportError> {
    let plan = ctx.plan;
    let mut stepper = m.init(&s.system)?;
    let mut state = s.initial.clone();
    let mut times = Vec::with_capacity(plan.cost_steps);
    for _ in 0..plan.cost_steps {
        let start = Instant::now();
        let ok = stepper.step(&s.system, &mut state, plan.cost_dt).is_ok();
        times.push(start.elapsed().as_secs_f64());
        if !ok {
            break;
        }
    }
    times.sort_by(f64::total_cmp);
    Ok(times[times.len() / 2])
}

/// The section's text and table, one row per method of `all` (the fixed-step methods, then
/// the embedded pairs).
fn methods_html(ctx: &Context, all: &[&dyn Integrator], rows: &[MethodRow]) -> String {
    let plan = ctx.plan;
    let f = TableFormat::of(
        rows.iter()
            .flat_map(|r| [r.step_seconds, r.stable_dt.value()]),
    );
    let cells: Vec<Vec<String>> = rows
        .iter()
        .zip(all)
        .map(|(r, m)| {
            vec![
                escape(r.method),
                r.order.to_string(),
                r.kind.to_string(),
                f.text(r.step_seconds),
                f.limit(r.stable_dt),
                escape(m.info().description),
            ]
        })
        .collect();
    let mut html = format!(
        "<p>Every method of timestep. Step cost: median wall time of one step on \
         <code>{}</code> over {} steps at dt = {} s from the initial state (the same dt \
         for every method; criterion benchmarks: docs/benchmarks.md). Stable dt: measured on <code>{}</code> \
         (next section). The embedded pairs (bs3, dopri5, tsit5) choose their own steps \
         under error control; their step cost here is one fixed step with their higher-order \
         weights, and their stable dt is not measured (n/a).</p>\n",
        plan.cost_scene,
        plan.cost_steps,
        format_number(plan.cost_dt),
        plan.cloth
    );
    html.push_str(&table(
        &[
            "method",
            "order",
            "kind",
            &format!("step cost on {} (s)", plan.cost_scene),
            &format!("stable dt on {} (s)", plan.cloth),
            "one step",
        ],
        &cells,
    ));
    html.push_str(&command("timestep methods"));
    html.push_str(&command(&format!(
        "cargo bench -p timestep-benches -- step/ (criterion step costs); timestep dt-limit --scene {}",
        plan.cloth
    )));
    html
}
