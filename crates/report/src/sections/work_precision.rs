//! Work-precision: error against wall time on `oscillator`, `pendulum` and the cloth, by the
//! sweeps and charts of `timestep-precision`, started from the limits already measured.
use super::stable_dt::Limits;
use super::{scene, Context, Section};
use crate::html::{command, escape, figure, table};
use crate::numbers::{format_number, TableFormat};
use crate::{Plan, ReportError};
use serde::Serialize;
use std::path::Path;
use timestep_integrators::pair_names;
use timestep_precision::{
    cheapest, start_dt, sweep, write_work_precision_svg, Reference, ReferenceOptions, SweepOptions,
    WorkPrecision, ERROR_LEVELS,
};

/// One measured point, as the page shows it.
#[derive(Debug, Clone, Serialize)]
pub struct WpPoint {
    /// Method name.
    pub method: String,
    /// Step (s).
    pub dt: f64,
    /// Max position error at t_end (m); `None` when diverged.
    pub error: Option<f64>,
    /// Wall time of the run, set-up included (s).
    pub seconds: f64,
    /// The run met the divergence rule.
    pub diverged: bool,
}

/// The cheapest method at one error level.
#[derive(Debug, Clone, Serialize)]
pub struct WpCheapest {
    /// Error level (m).
    pub level: f64,
    /// The fastest method reaching it.
    pub method: String,
    /// Its dt (s).
    pub dt: f64,
    /// Its wall time (s).
    pub seconds: f64,
    /// Interpolated between measured points (log-log) rather than measured.
    pub interpolated: bool,
}

/// One scene's work-precision figures.
#[derive(Debug, Clone, Serialize)]
pub struct SceneWorkPrecision {
    /// Scene name.
    pub scene: String,
    /// End time (s).
    pub t_end: f64,
    /// Chart file.
    pub chart: String,
    /// Reference step (s).
    pub reference_dt: f64,
    /// Difference (m) between the reference runs at dt and dt/2.
    pub reference_check: f64,
    /// Every point.
    pub points: Vec<WpPoint>,
    /// The cheapest method per error level.
    pub cheapest: Vec<WpCheapest>,
    /// The wall-time budget of one run (s): a run over it ends its method's sweep.
    pub run_budget_seconds: f64,
    /// The methods whose sweep a run over the budget cut short (fewer points than planned).
    pub stopped_early: Vec<String>,
}

/// The scenes of the section.
pub fn scenes(plan: &Plan) -> [&'static str; 3] {
    ["oscillator", "pendulum", plan.cloth]
}

/// Runs longer than this (s) are timed once, by the run that gives their error.
pub const REPORT_SLOW_RUN: f64 = 0.02;

/// The wall-time budget (s) of one reference check run: in effect none. A budget would stop
/// the halvings at a step that depends on the machine's load (two full reports in a row
/// resolved cloth-16 at 2.6e-5 and 5.2e-5 s under the 2 s budget this replaced), and so every
/// error of the section; the four halvings bound the work instead.
pub const REPORT_REFERENCE_BUDGET: f64 = 1e9;

/// The options of the section's sweeps (their dts aside), the reference cached in `out`.
pub fn sweep_options(plan: &Plan, out: &Path) -> SweepOptions {
    let quick = plan.mode == "quick";
    SweepOptions {
        budget: if quick { 0.05 } else { 0.2 },
        repeats: 1,
        // A run over 20 ms is timed by the run that gives its error: its first-run effects
        // (caches, page faults) are a small part of it, and the section runs it once, not
        // twice (23.4 to 17.4 s of the full report, docs/report.md).
        slow_run: REPORT_SLOW_RUN,
        points: if quick { 4 } else { 8 },
        measure: plan.measure,
        // A cheaper reference than `timestep work-precision`'s: fewer halvings, and no
        // wall-time budget per check run (`REPORT_REFERENCE_BUDGET`).
        reference: ReferenceOptions {
            tolerance: 1e-8,
            max_halvings: 4,
            budget: REPORT_REFERENCE_BUDGET,
            ..ReferenceOptions::default()
        },
        cache_dir: Some(out.to_path_buf()),
        ..SweepOptions::default()
    }
}

/// Sweep one method at a time from its measured limit (so the limits are not measured twice),
/// the reference cached in the report directory, and join the sweeps.
fn scene_sweep(
    ctx: &Context,
    name: &'static str,
    limits: &Limits,
) -> Result<WorkPrecision, ReportError> {
    let s = scene(name)?;
    let base = sweep_options(ctx.plan, ctx.out);
    let pairs = pair_names();
    let bar = ctx.progress.phase(
        &format!("work-precision on {name} (timed)"),
        ctx.methods.len() + 1,
    );
    let mut joined: Option<WorkPrecision> = None;
    for m in ctx.methods {
        let method = m.info().name;
        let limit = limits
            .measured(name, method)
            .unwrap_or(timestep_stability::Limit::Infinite);
        let start = start_dt(limit, base.start_factor, base.max_dt);
        let opts = SweepOptions {
            dts: Some(
                (0..base.points)
                    .map(|k| start / 2f64.powi(k as i32))
                    .collect(),
            ),
            ..base.clone()
        };
        let one = timestep_integrators::by_name(method)?;
        let wp = sweep(&s, std::slice::from_ref(&one), &opts)?;
        match &mut joined {
            None => joined = Some(wp),
            Some(j) => {
                j.points.extend(wp.points);
                j.starts.extend(wp.starts);
                j.stopped_early.extend(wp.stopped_early);
            }
        }
        bar.inc(1);
    }
    // The embedded pairs, each swept over rtol = atol = 1e-2, 1e-3, ... (as many tolerances
    // as dt points), by the same budget rule.
    let opts = SweepOptions {
        dts: Some(Vec::new()),
        pairs: pairs.iter().map(|p| p.to_string()).collect(),
        ..base.clone()
    };
    let wp = sweep(&s, &[], &opts)?;
    bar.inc(1);
    bar.finish_and_clear();
    let mut joined = joined.expect("at least one method");
    joined.points.extend(wp.points);
    joined.starts.extend(wp.starts);
    joined.stopped_early.extend(wp.stopped_early);
    Ok(joined)
}

/// The rk4 references of the section's scenes, computed (or found) and cached in the report
/// directory, where the timed sweeps then load them: they are untimed work.
pub fn references(ctx: &Context) -> Result<(), ReportError> {
    let opts = sweep_options(ctx.plan, ctx.out);
    for name in scenes(ctx.plan) {
        let s = scene(name)?;
        let t_end = opts.validate(&s)?;
        Reference::obtain(&s, t_end, opts.cache_dir.as_deref(), &opts.reference)?;
    }
    Ok(())
}

/// The sweeps, charts and cheapest tables of the three scenes.
pub fn build(
    ctx: &Context,
    limits: &Limits,
) -> Result<(Vec<SceneWorkPrecision>, Section), ReportError> {
    let mut html = String::from(
        "<p>Speed against accuracy: for each method, dt halves from 0.9 x its measured stable \
         dt (capped at 1/30 s), and each run gives the max over particles of the position \
         error at t_end against a converged rk4 reference (metres) and its wall time, set-up \
         included (seconds, one run at a time: a run over 20 ms is timed by the run that gives its error, a shorter one by one more run after it; `timestep work-precision` takes the median of 3). The embedded \
         pairs (bs3, dopri5, tsit5) control their own steps: they are swept over rtol = atol = \
         1e-2, 1e-3, ... instead, each point at its mean step. Lower left is \
         better. Crosses on the top edge: diverged runs. The sweep of a method stops once one \
         run exceeds the budget.</p>\n",
    );
    let mut summary = Vec::new();
    for name in scenes(ctx.plan) {
        let wp = scene_sweep(ctx, name, limits)?;
        let chart = format!("work-precision-{name}.svg");
        let file = wp.points_file();
        write_work_precision_svg(&ctx.file(&chart), &file)?;
        let s = scene_summary(name, chart, &wp, &file);
        html.push_str(&scene_html(&s));
        summary.push(s);
    }
    Ok((
        summary,
        Section {
            id: "work-precision",
            title: "Work-precision: error against wall time".into(),
            html,
        },
    ))
}

/// One scene's figures: its points and the cheapest method at each error level.
fn scene_summary(
    name: &str,
    chart: String,
    wp: &WorkPrecision,
    file: &timestep_precision::PointsFile,
) -> SceneWorkPrecision {
    let points: Vec<WpPoint> = wp
        .points
        .iter()
        .map(|p| WpPoint {
            method: p.method.clone(),
            dt: p.dt,
            error: p.error,
            seconds: p.seconds,
            diverged: p.diverged,
        })
        .collect();
    let cheap: Vec<WpCheapest> = cheapest(file, &ERROR_LEVELS)
        .into_iter()
        .map(|c| WpCheapest {
            level: c.level,
            method: c.best.method,
            dt: c.best.dt,
            seconds: c.best.seconds,
            interpolated: c.best.interpolated,
        })
        .collect();
    SceneWorkPrecision {
        scene: name.to_string(),
        t_end: wp.t_end,
        chart,
        reference_dt: wp.reference.dt,
        reference_check: wp.reference.check_difference,
        points,
        cheapest: cheap,
        run_budget_seconds: wp.budget,
        stopped_early: wp.stopped_early.clone(),
    }
}

/// The note beside a chart that says which sweeps the budget cut short.
fn stopped_early_note(s: &SceneWorkPrecision) -> String {
    let budget = format_number(s.run_budget_seconds);
    if s.stopped_early.is_empty() {
        format!("<p class=\"cut\">No sweep was cut short: every run took under {budget} s.</p>\n")
    } else {
        format!(
            "<p class=\"cut\">Cut short by the budget (a run over {budget} s ends a method's \
             sweep, so these lines have fewer points): {}.</p>\n",
            s.stopped_early
                .iter()
                .map(|m| escape(m))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

/// One scene's part of the section: its chart, reference, cheapest table and every point.
fn scene_html(s: &SceneWorkPrecision) -> String {
    let name = &s.scene;
    let mut html = String::new();
    html.push_str(&format!(
        "<h3><code>{name}</code>, t_end = {} s</h3>\n",
        format_number(s.t_end)
    ));
    html.push_str(&figure(
        &s.chart,
        &format!("{name}: max position error at t_end (m) against wall time (s)"),
    ));
    html.push_str(&stopped_early_note(s));
    html.push_str(&format!(
        "<p>Reference: rk4 at dt = {} s; the run at dt/2 differs by {} m.</p>\n",
        format_number(s.reference_dt),
        format_number(s.reference_check)
    ));
    let f = TableFormat::of(s.cheapest.iter().flat_map(|c| [c.level, c.dt, c.seconds]));
    let rows: Vec<Vec<String>> = s
        .cheapest
        .iter()
        .map(|c| {
            vec![
                f.text(c.level),
                escape(&c.method),
                f.text(c.dt),
                f.text(c.seconds),
                if c.interpolated {
                    "interpolated"
                } else {
                    "measured"
                }
                .into(),
            ]
        })
        .collect();
    html.push_str(&table(
        &[
            "error level (m)",
            "cheapest method",
            "dt (s)",
            "wall time (s)",
            "point",
        ],
        &rows,
    ));
    let f = TableFormat::of(
        s.points
            .iter()
            .flat_map(|p| [p.dt, p.error.unwrap_or(0.0), p.seconds]),
    );
    let rows: Vec<Vec<String>> = s
        .points
        .iter()
        .map(|p| {
            vec![
                escape(&p.method),
                f.text(p.dt),
                p.error.map_or("diverged".into(), |e| f.text(e)),
                f.text(p.seconds),
            ]
        })
        .collect();
    html.push_str("<details><summary>every point</summary>\n");
    html.push_str(&table(
        &["method", "dt (s)", "error (m)", "wall time (s)"],
        &rows,
    ));
    html.push_str("</details>\n");
    html.push_str(&command(&format!(
        "timestep work-precision --scene {name} --method all --out wp-{name}"
    )));
    html
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each scene's reference (the quick report's scenes) ends its halvings by the tolerance
    /// or by running out of them, never by a check run's wall time: the same reference on
    /// every run, at any load. Seen failing with a budget of 1e-9 s.
    #[test]
    fn the_references_stop_by_tolerance_or_halvings_not_by_time() {
        let plan = Plan::quick();
        let opts = sweep_options(&plan, Path::new("unused")).reference;
        for name in scenes(&plan) {
            let s = scene(name).unwrap();
            let r = Reference::obtain(&s, s.t_end, None, &opts).unwrap();
            assert!(
                r.check_difference <= opts.tolerance || r.halvings == opts.max_halvings,
                "{name}: {} halvings, check {}",
                r.halvings,
                r.check_difference
            );
        }
    }
}
