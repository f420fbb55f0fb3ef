//! `timestep`: run scenes, list methods, measure convergence and stability.
#![warn(missing_docs)]

use anyhow::Result;
use clap::{Parser, Subcommand};
use timestep_charts::number_format::readable;

mod advise;
mod convergence;
mod dt_limit;
mod joules;
mod method_name;
mod methods;
mod output;
mod report;
mod run;
mod scene_name;
mod seconds;
mod stability;
mod whole_number;
mod work;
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
    /// Run a scene with one method to t_end (a progress line on a terminal after 1 s; exit
    /// status 3 if it diverges).
    Run(run::RunArgs),
    /// List every method with its order, kind and description.
    Methods(methods::MethodsArgs),
    /// Measure the observed order of a method on a scene (dt = --dt-max / 2^i, default 2^-4 ...
    /// 2^-8 s), and say when the points are not in the asymptotic range.
    Convergence(convergence::ConvergenceArgs),
    /// Stability regions and boundary intercepts of the methods (SVG plots with --out).
    Stability(stability::StabilityArgs),
    /// The largest stable dt of a scene per method, predicted and measured.
    DtLimit(dt_limit::DtLimitArgs),
    /// The HTML report: methods, stability, energy, failures, energy ledger, replay.
    Report(report::ReportArgs),
    /// Error against wall time per method (dt sweeps from the stable dt; SVG and JSON with --out).
    WorkPrecision(work_precision::WorkPrecisionArgs),
    /// Which method, with how many substeps per frame (at its measured stable dt), steps a
    /// scene most cheaply, and why; near-equal costs are a tie naming both.
    Advise(advise::AdviseArgs),
}

/// Help and version print as clap prints them; any other parse error becomes the one
/// `error:` line on stderr, exit code 2, that every bad input gets (docs/errors.md).
fn exit_on_parse_error(err: clap::Error) -> ! {
    use clap::error::ErrorKind;
    if matches!(
        err.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        err.exit();
    }
    let text = err.render().to_string();
    let line: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| {
            !l.is_empty() && !l.starts_with("Usage:") && !l.starts_with("For more information")
        })
        .collect();
    eprintln!("{}", line.join(" "));
    std::process::exit(2);
}

/// Restore the default action of SIGPIPE (terminate quietly), which Rust's runtime sets to
/// "ignore": otherwise `timestep methods --json | head` panics on the first write after `head`
/// exits ("failed printing to stdout: Broken pipe"). What every Unix filter does.
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called first in `main`, before any thread exists; SIG_DFL is a valid handler.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// A diverged run, its result already printed and written, exits with status 3 (a note on
/// stderr says so); any other run goes on to exit 0.
fn exit_on_divergence(outcome: run::Outcome) {
    if let run::Outcome::Diverged { step, time, hint } = outcome {
        let at = match (step, time) {
            (Some(k), Some(t)) => format!(" at step {k} (t = {} s)", readable(t)),
            _ => String::new(),
        };
        eprintln!(
            "note: the run diverged{at}: exit status {} (--allow-divergence exits 0); {hint}",
            run::Outcome::DIVERGED_STATUS
        );
        std::process::exit(run::Outcome::DIVERGED_STATUS);
    }
}

fn main() {
    restore_sigpipe();
    let cli = Cli::try_parse().unwrap_or_else(|err| exit_on_parse_error(err));
    let result: Result<()> = match cli.command {
        Command::Run(args) => run::run(&args).map(exit_on_divergence),
        Command::Methods(args) => methods::methods(&args),
        Command::Convergence(args) => convergence::convergence(&args),
        Command::Stability(args) => stability::stability(&args),
        Command::DtLimit(args) => dt_limit::dt_limit(&args),
        Command::Report(args) => report::report(&args),
        Command::WorkPrecision(args) => work_precision::work_precision(&args),
        Command::Advise(args) => advise::advise_command(&args),
    };
    if let Err(err) = result {
        eprintln!("error: {err:#}");
        std::process::exit(2);
    }
}
