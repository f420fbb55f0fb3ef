//! `timestep`: run scenes, list methods, measure convergence and stability.
#![warn(missing_docs)]

use anyhow::Result;
use clap::{Parser, Subcommand};

mod convergence;
mod dt_limit;
mod methods;
mod output;
mod report;
mod run;
mod stability;
mod work_precision;

/// Time integration for physics-based animation.
#[derive(Parser, Debug)]
#[command(name = "timestep", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scene with one method to t_end.
    Run(run::RunArgs),
    /// List every method with its order, kind and description.
    Methods(methods::MethodsArgs),
    /// Measure the observed order of a method on a scene (dt = 2^-4 ... 2^-8 s).
    Convergence(convergence::ConvergenceArgs),
    /// Stability regions and boundary intercepts of the methods (SVG plots with --out).
    Stability(stability::StabilityArgs),
    /// The largest stable dt of a scene per method, predicted and measured.
    DtLimit(dt_limit::DtLimitArgs),
    /// The HTML report: methods, stability, energy, failures, energy ledger, replay.
    Report(report::ReportArgs),
    /// Error against wall time per method (dt sweeps from the stable dt; SVG and JSON with --out).
    WorkPrecision(work_precision::WorkPrecisionArgs),
}

fn main() {
    let cli = Cli::parse();
    let result: Result<()> = match cli.command {
        Command::Run(args) => run::run(&args),
        Command::Methods(args) => methods::methods(&args),
        Command::Convergence(args) => convergence::convergence(&args),
        Command::Stability(args) => stability::stability(&args),
        Command::DtLimit(args) => dt_limit::dt_limit(&args),
        Command::Report(args) => report::report(&args),
        Command::WorkPrecision(args) => work_precision::work_precision(&args),
    };
    if let Err(err) = result {
        eprintln!("error: {err:#}");
        std::process::exit(2);
    }
}
