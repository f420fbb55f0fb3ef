//! `timestep report`: parse the flags and call `timestep-report`.
use anyhow::{Context, Result};
use clap::Args;
use std::path::PathBuf;
use timestep_report::{
    build_report, prepare_out_dir, report_bound, Plan, ReportError, ReportOptions,
};

/// Arguments of `timestep report`.
#[derive(Args, Debug)]
pub struct ReportArgs {
    /// Directory to write index.html, the charts and summary.json into (updated in place).
    #[arg(long, default_value = "report")]
    out: PathBuf,
    /// The quick variant: smaller chain and cloth, shorter stable-dt horizons.
    #[arg(long)]
    quick: bool,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
    /// Print the JSON summary of every figure (every number at full f64 precision; the page
    /// rounds to 4 digits) instead of the path and time.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    work: crate::work::MaxSteps,
}

/// `timestep report`.
pub fn report(args: &ReportArgs) -> Result<()> {
    let options = ReportOptions {
        out: args.out.clone(),
        quick: args.quick,
        progress: !args.quiet && !args.json,
        max_steps: args.work.max_steps,
    };
    // The work, bounded before any (and before --out is created).
    let plan = if args.quick {
        Plan::quick()
    } else {
        Plan::full()
    };
    let work = format!("the {} report", plan.mode);
    report_bound(&plan, &timestep_integrators::registry(), &args.out)
        .map_err(|e| match e {
            ReportError::Precision(e) => crate::work::refuse_work(e, "", &work),
            e => anyhow::Error::new(e).context(work.clone()),
        })
        .and_then(|b| {
            b.check(&work, options.max_steps)
                .map_err(|e| crate::work::refuse_work(e, "", &work))
        })?;
    prepare_out_dir(&args.out)?;
    let summary = build_report(&options).context("building the report")?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!("report: {}", summary.index);
        println!(
            "total time {} s",
            timestep_charts::number_format::readable(summary.seconds)
        );
    }
    Ok(())
}
