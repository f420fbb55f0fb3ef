//! The frame-budget table on the plan's budget cloth (cloth-32; cloth-16 is won by symplectic
//! Euler at every budget): what each method does within 1, 4 and 16 ms
//! of CPU per 60 fps frame (docs/benchmarks.md, "Frame budget").
use super::{scene, Context, Section};
use crate::html::{command, escape, table};
use crate::numbers::TableFormat;
use crate::ReportError;
use serde::Serialize;
use timestep_precision::{
    frame_budget, report_candidates, BudgetEntry, FrameBudget, BUDGETS_MS, ERROR_TIME, RUN_TIME,
};

/// One candidate's measures as the page shows them (4 digits).
#[derive(Debug, Clone, Serialize)]
pub struct BudgetRow {
    /// Candidate label.
    pub label: String,
    /// CPU per frame (ms).
    pub ms_per_frame: f64,
    /// Max particle error at 0.5 s (m); `None`: diverged before.
    pub error: Option<f64>,
    /// Largest spring strain over the run.
    pub max_strain: f64,
    /// Mean kinetic energy of the second half over the reference's.
    pub kinetic_energy_ratio: Option<f64>,
    /// True when the run met the divergence rule.
    pub diverged: bool,
}

/// The section's figures.
#[derive(Debug, Clone, Serialize)]
pub struct BudgetSummary {
    /// Scene name.
    pub scene: String,
    /// The reference first, then every candidate.
    pub rows: Vec<BudgetRow>,
    /// The winner of each budget of [`BUDGETS_MS`], `None` when nothing fits.
    pub winners: Vec<Option<String>>,
}

fn row(e: &BudgetEntry) -> BudgetRow {
    BudgetRow {
        label: e.label.clone(),
        ms_per_frame: e.ms_per_frame,
        error: e.error,
        max_strain: e.max_strain,
        kinetic_energy_ratio: e.kinetic_energy_ratio,
        diverged: e.diverged,
    }
}

fn text(f: TableFormat, x: Option<f64>) -> String {
    x.map_or("-".into(), |x| f.text(x))
}

/// The verdict table: one row per budget, the winner, then each method's best.
fn verdict_table(t: &FrameBudget) -> String {
    let methods: Vec<&str> = t.budgets[0]
        .best
        .iter()
        .map(|b| b.method.as_str())
        .collect();
    let mut header = vec!["budget (ms/frame)", "winner (lowest error at 0.5 s)"];
    header.extend(methods.iter().copied());
    let f = TableFormat::of(
        t.budgets
            .iter()
            .flat_map(|b| b.best.iter())
            .filter_map(|m| m.entry.as_ref().and_then(|e| row(e).error)),
    );
    let rows: Vec<Vec<String>> = t
        .budgets
        .iter()
        .map(|b| {
            let mut cells = vec![
                format!("{}", b.budget_ms),
                escape(b.winner.as_deref().unwrap_or("none fits")),
            ];
            cells.extend(b.best.iter().map(|m| {
                m.entry.as_ref().map_or("-".into(), |e| {
                    let r = row(e);
                    format!("{} ({} m)", escape(&r.label), text(f, r.error))
                })
            }));
            cells
        })
        .collect();
    table(&header, &rows)
}

/// Every candidate's measures.
fn entries_table(rows: &[BudgetRow]) -> String {
    let header = [
        "candidate",
        "ms/frame",
        "error at 0.5 s (m)",
        "max strain",
        "KE ratio (1-2 s)",
        "diverged",
    ];
    let f = TableFormat::of(rows.iter().flat_map(|r| {
        [
            Some(r.ms_per_frame),
            r.error,
            Some(r.max_strain),
            r.kinetic_energy_ratio,
        ]
        .into_iter()
        .flatten()
    }));
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                escape(&r.label),
                f.text(r.ms_per_frame),
                text(f, r.error),
                f.text(r.max_strain),
                text(f, r.kinetic_energy_ratio),
                if r.diverged { "yes" } else { "no" }.into(),
            ]
        })
        .collect();
    table(&header, &cells)
}

/// Measure the frame-budget table on the plan's budget cloth.
pub fn build(ctx: &Context) -> Result<(BudgetSummary, Section), ReportError> {
    let sc = scene(ctx.plan.budget_cloth)?;
    let candidates = report_candidates();
    let t = frame_budget(&sc, &candidates, &BUDGETS_MS, &mut |_| {})?;
    let summary = BudgetSummary {
        scene: t.scene.clone(),
        rows: std::iter::once(&t.reference)
            .chain(&t.entries)
            .map(row)
            .collect(),
        winners: t.budgets.iter().map(|b| b.winner.clone()).collect(),
    };
    let mut html = format!(
        "<p>{} at 60 frames per second: each candidate runs {RUN_TIME} s; its error is the \
         largest particle distance to RK4 at 1/30720 s at t = {ERROR_TIME} s, its strain the \
         largest spring strain seen at a frame, its KE ratio the mean kinetic energy of the \
         second half over the reference's (below 1: over-damped). CPU is the process's CPU time (every thread of the run) per \
         frame on this machine; a budget fits an entry whose time is at most the budget.</p>\n",
        escape(&t.scene)
    );
    html.push_str(&verdict_table(&t));
    html.push_str(&format!(
        "<details><summary>Every candidate's measures ({} rows)</summary>\n{}</details>\n",
        summary.rows.len(),
        entries_table(&summary.rows)
    ));
    html.push_str(&command(&format!(
        "timestep advise --scene {} --budget-ms 1,4,16",
        t.scene
    )));
    let section = Section {
        id: "frame-budget",
        title: format!("Frame budget: {} at 60 fps", t.scene),
        html,
    };
    Ok((summary, section))
}
