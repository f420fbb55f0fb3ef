//! The timestep report: one static HTML page (no server, no network) that tells the story of
//! the methods: the methods table, stability regions and intercepts, the stable dt of each
//! standard scene predicted and measured, energy against time, the phase portrait, where
//! methods fail, the energy ledger and a replay. It composes the results and charts of
//! `timestep-stability` (and of the integrators' energy ledger) and computes nothing they
//! already compute. How to read each section: `docs/report.md`.
//!
//! ```no_run
//! use timestep_report::{build_report, ReportOptions};
//! let summary = build_report(&ReportOptions::new("report", true)).unwrap();
//! println!("{} sections, {} s", summary.sections.len(), summary.seconds);
//! ```
#![warn(missing_docs)]

/// The crate README's example, run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

mod answer;
mod doc_links;
mod error;
mod html;
mod numbers;
mod page;
mod plan;
mod progress;
mod runs;
pub mod sections;
mod work;

pub use error::ReportError;
pub use numbers::{format_number, round4, LimitValue, RoundOff, TableFormat};
pub use page::PAGE_WIDTH_PX;
pub use plan::Plan;
pub use progress::Progress;
pub use runs::{trace, Trace};
pub use sections::SECTION_IDS;
pub use work::report_bound;

use sections::Section;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The file name of the page.
pub const INDEX_HTML: &str = "index.html";
/// The file name of the JSON summary written beside the page.
pub const SUMMARY_JSON: &str = "summary.json";

/// How to build a report.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportOptions {
    /// The directory to write (created if missing; other files in it are left alone).
    pub out: PathBuf,
    /// The quick variant (smaller scenes, shorter horizons).
    pub quick: bool,
    /// Progress bars on a terminal.
    pub progress: bool,
    /// Most steps the report may take, counted before any run by [`report_bound`] (default
    /// 1e9, `DEFAULT_MAX_STEPS`); more is `PrecisionError::TooManySteps`.
    pub max_steps: usize,
}

impl ReportOptions {
    /// Options for `out`, full or quick, with progress bars.
    pub fn new(out: impl Into<PathBuf>, quick: bool) -> Self {
        Self {
            out: out.into(),
            quick,
            progress: true,
            max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
        }
    }
}

/// Every figure of the page, machine-readable (`timestep report --json`).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// `full` or `quick`.
    pub mode: &'static str,
    /// The page.
    pub index: String,
    /// Wall time of the whole report (s).
    pub seconds: f64,
    /// Wall time of each phase (s).
    pub phases: Vec<PhaseTime>,
    /// Section ids, in page order.
    pub sections: Vec<&'static str>,
    /// The methods table.
    pub methods: sections::methods::MethodsSummary,
    /// Stability overlay and intercepts.
    pub stability: sections::stability::StabilitySummary,
    /// Stable dt per scene.
    pub stable_dt: Vec<sections::stable_dt::SceneLimits>,
    /// Work-precision per scene.
    pub work_precision: Vec<sections::work_precision::SceneWorkPrecision>,
    /// The frame-budget table on the cloth.
    pub frame_budget: sections::frame_budget::BudgetSummary,
    /// Energy against time.
    pub energy: Vec<sections::energy::EnergyChart>,
    /// Phase portrait.
    pub phase_portrait: sections::energy::PhaseSummary,
    /// Where methods fail.
    pub failures: sections::failures::FailureSummary,
    /// The energy ledger.
    pub ledger: Vec<sections::ledger::SceneLedger>,
    /// The replay.
    pub replay: sections::replay::ReplaySummary,
}

/// Wall time of one phase of the report.
#[derive(Debug, Clone, Serialize)]
pub struct PhaseTime {
    /// What was computed.
    pub phase: &'static str,
    /// Wall time (s).
    pub seconds: f64,
    /// True for the untimed phases, which run side by side (their times overlap; the report's
    /// `seconds` is the wall time of all of it).
    pub side_by_side: bool,
}

/// Create `out` if needed and check that files can be written in it, before any work.
pub fn prepare_out_dir(out: &Path) -> Result<(), ReportError> {
    let fail = |reason: String| ReportError::OutDir {
        path: out.display().to_string(),
        reason,
    };
    if out.exists() && !out.is_dir() {
        return Err(fail("exists and is not a directory".into()));
    }
    std::fs::create_dir_all(out).map_err(|e| fail(format!("cannot create it: {e}")))?;
    let probe = out.join(".timestep-report-probe");
    std::fs::write(&probe, b"").map_err(|e| fail(format!("cannot write in it: {e}")))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Compute every section, write the charts, `index.html` and `summary.json` into
/// `options.out` (files of other names there are left alone) and return the summary.
pub fn build_report(options: &ReportOptions) -> Result<Summary, ReportError> {
    let start = Instant::now();
    let plan = if options.quick {
        Plan::quick()
    } else {
        Plan::full()
    };
    let methods = timestep_integrators::registry();
    report_bound(&plan, &methods, &options.out)?
        .check(&format!("the {} report", plan.mode), options.max_steps)?;
    prepare_out_dir(&options.out)?;
    let ctx = sections::Context {
        out: &options.out,
        plan: &plan,
        methods: &methods,
        progress: Progress::new(options.progress),
    };
    let Untimed {
        mut phases,
        stable: (stable_dt, limits, stable_section),
        ledger: (ledger, ledger_section),
        stability: (stability, stability_section),
        energy: (energy, phase_portrait, [energy_section, phase_section]),
        failures: (failures, failures_section),
        replay: (replay, replay_section),
    } = untimed_work(&ctx)?;
    // Timed work runs alone, after the untimed work above.
    let (methods_summary, methods_section) = timed(&mut phases, "step costs (timed)", || {
        sections::methods::build(&ctx, &limits)
    })?;
    let (work_precision, wp_section) = timed(&mut phases, "work-precision (timed)", || {
        sections::work_precision::build(&ctx, &limits)
    })?;
    let (frame_budget, budget_section) = timed(&mut phases, "frame budget (timed)", || {
        sections::frame_budget::build(&ctx)
    })?;
    let sections = vec![
        methods_section,
        stability_section,
        stable_section,
        wp_section,
        budget_section,
        energy_section,
        phase_section,
        failures_section,
        ledger_section,
        replay_section,
    ];
    let index = options.out.join(INDEX_HTML);
    let summary = Summary {
        mode: plan.mode,
        index: index.display().to_string(),
        seconds: start.elapsed().as_secs_f64(),
        phases,
        sections: sections.iter().map(|s| s.id).collect(),
        methods: methods_summary,
        stability,
        stable_dt,
        work_precision,
        frame_budget,
        energy,
        phase_portrait,
        failures,
        ledger,
        replay,
    };
    write_files(&options.out, &index, &plan, &sections, &summary)?;
    Ok(summary)
}

/// What the untimed phases give: each section's figures and HTML, and the phases' times.
struct Untimed {
    phases: Vec<PhaseTime>,
    stable: (
        Vec<sections::stable_dt::SceneLimits>,
        sections::stable_dt::Limits,
        Section,
    ),
    ledger: (Vec<sections::ledger::SceneLedger>, Section),
    stability: (sections::stability::StabilitySummary, Section),
    energy: (
        Vec<sections::energy::EnergyChart>,
        sections::energy::PhaseSummary,
        [Section; 2],
    ),
    failures: (sections::failures::FailureSummary, Section),
    replay: (sections::replay::ReplaySummary, Section),
}

/// The untimed work, in two branches side by side on the pool's threads (each also parallel
/// across methods inside): the bisections, then the ledger that starts from their limits;
/// beside them the regions, the work-precision references (cached in `out` for the timed
/// sweeps), and the energy, failure and replay runs. Every phase is marked `side_by_side`.
fn untimed_work(ctx: &sections::Context) -> Result<Untimed, ReportError> {
    let (bisections, beside) = rayon::join(
        || {
            let mut phases = Vec::new();
            let stable = timed(&mut phases, "stable dt (bisection)", || {
                sections::stable_dt::build(ctx)
            })?;
            let ledger = timed(&mut phases, "energy ledger", || {
                sections::ledger::build(ctx, &stable.1)
            })?;
            Ok::<_, ReportError>((phases, stable, ledger))
        },
        || {
            let mut phases = Vec::new();
            let stability = timed(&mut phases, "stability regions", || {
                sections::stability::build(ctx)
            })?;
            timed(&mut phases, "work-precision references", || {
                sections::work_precision::references(ctx)
            })?;
            let energy = timed(&mut phases, "energy and phase portrait", || {
                sections::energy::build(ctx)
            })?;
            let failures = timed(&mut phases, "failures", || sections::failures::build(ctx))?;
            let replay = timed(&mut phases, "replay", || sections::replay::build(ctx))?;
            Ok::<_, ReportError>((phases, stability, energy, failures, replay))
        },
    );
    let (mut phases, stable, ledger) = bisections?;
    let (beside_phases, stability, energy, failures, replay) = beside?;
    phases.extend(beside_phases);
    for p in &mut phases {
        p.side_by_side = true;
    }
    Ok(Untimed {
        phases,
        stable,
        ledger,
        stability,
        energy,
        failures,
        replay,
    })
}

/// Run one phase of the report, recording its wall time in `phases`.
fn timed<T>(
    phases: &mut Vec<PhaseTime>,
    phase: &'static str,
    run: impl FnOnce() -> Result<T, ReportError>,
) -> Result<T, ReportError> {
    let since = Instant::now();
    let value = run()?;
    phases.push(PhaseTime {
        phase,
        seconds: since.elapsed().as_secs_f64(),
        side_by_side: false,
    });
    Ok(value)
}

/// Write the page to `index` and `summary.json` beside it, in `out`.
fn write_files(
    out: &Path,
    index: &Path,
    plan: &Plan,
    sections: &[sections::Section],
    summary: &Summary,
) -> Result<(), ReportError> {
    let write = |path: &Path, text: &str| {
        std::fs::write(path, text).map_err(|source| ReportError::Write {
            path: path.display().to_string(),
            source,
        })
    };
    write(index, &page::render(plan, sections, summary))?;
    write(
        &out.join(SUMMARY_JSON),
        &serde_json::to_string_pretty(summary)?,
    )
}
