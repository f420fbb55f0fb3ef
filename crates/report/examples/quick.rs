//! Write the quick report into a directory given on the command line (default `report-quick`).
use timestep_report::{build_report, ReportOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "report-quick".into());
    let summary = build_report(&ReportOptions::new(out, true))?;
    println!("{} ({} s)", summary.index, summary.seconds);
    Ok(())
}
