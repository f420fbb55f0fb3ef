//! `timestep work-precision`: error against wall time per method, from the measured stable dt.
use crate::run::load_scene;
use anyhow::{bail, Context, Result};
use clap::Args;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use timestep_charts::number_format::readable;
use timestep_integrators::{by_name, embedded_pair, pair_names, registry, Integrator};
use timestep_precision::{
    cheapest_markdown, sweep_with_progress, write_outputs, Progress, ReferenceOptions,
    SweepOptions, WorkPrecision,
};

/// Arguments of `timestep work-precision`.
#[derive(Args, Debug)]
pub struct WorkPrecisionArgs {
    /// A built-in scene (oscillator, damped-oscillator, pendulum, chain-N, cloth-N) or a TOML file.
    #[arg(long)]
    scene: String,
    /// Method names (see `timestep methods`), repeated or space-separated, or `all`. The
    /// embedded pairs (bs3, dopri5, tsit5) are swept over rtol = atol = 1e-2 ... 1e-8.
    #[arg(long, num_args = 1.., default_value = "all", value_parser = crate::method_name::MethodName(true))]
    method: Vec<String>,
    /// End time (s); defaults to the scene's t_end.
    #[arg(long = "t-end", allow_hyphen_values = true, value_parser = crate::seconds::Seconds("--t-end"))]
    t_end: Option<f64>,
    /// Write work-precision.svg, error-vs-dt.svg, points.json and cheapest.md here, and cache
    /// the reference here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// A run longer than this (s) ends its method's sweep.
    #[arg(long, allow_hyphen_values = true, default_value_t = SweepOptions::default().budget)]
    budget: f64,
    /// A reference check run longer than this (s) ends the halving of the reference's dt
    /// (big scenes: cloth-32 needs more than the default).
    #[arg(long = "reference-budget", allow_hyphen_values = true, default_value_t = ReferenceOptions::default().budget)]
    reference_budget: f64,
    /// Most halvings of the reference's dt while its check exceeds the target (each doubles
    /// the reference's cost).
    #[arg(long = "reference-halvings", default_value_t = ReferenceOptions::default().max_halvings)]
    reference_halvings: usize,
    /// Timed runs per point (median; 1 for runs over 1 s).
    #[arg(long, default_value_t = SweepOptions::default().repeats, allow_hyphen_values = true,
        value_parser = crate::whole_number::WholeNumber("--repeats"))]
    repeats: usize,
    /// Print points.json to stdout instead of the tables.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    work: crate::work::MaxSteps,
}

/// Fixed-dt methods (dt sweeps) and embedded-pair names (tolerance sweeps).
type Selection = (Vec<Box<dyn Integrator>>, Vec<String>);

/// The fixed-dt methods and the embedded pairs `--method` names.
fn methods(names: &[String]) -> Result<Selection> {
    if names.iter().any(|n| n == "all") {
        if names.len() > 1 {
            bail!("--method all cannot be combined with method names");
        }
        let pairs = pair_names().into_iter().map(String::from).collect();
        return Ok((registry(), pairs));
    }
    let mut fixed = Vec::new();
    let mut pairs = Vec::new();
    for n in names {
        if embedded_pair(n).is_some() {
            pairs.push(n.clone());
        } else {
            fixed.push(by_name(n).context("--method (or `all`)")?);
        }
    }
    Ok((fixed, pairs))
}

/// Create `dir` and prove a file can be written there, before any work. On failure the
/// directories it created on the way are removed again: a refused `--out` leaves nothing.
fn writable(dir: &Path) -> Result<()> {
    let probe = dir.join(".work-precision-write-test");
    let missing: Vec<&Path> = dir
        .ancestors()
        .take_while(|a| !a.as_os_str().is_empty() && !a.exists())
        .collect();
    std::fs::create_dir_all(dir)
        .and_then(|()| std::fs::write(&probe, b""))
        .and_then(|()| std::fs::remove_file(&probe))
        .inspect_err(|_| {
            // Deepest first; each was missing before, so only what this call created goes.
            for created in &missing {
                let _ = std::fs::remove_dir(created);
            }
        })
        .with_context(|| format!("--out {}: cannot write there", dir.display()))
}

fn print_tables(wp: &WorkPrecision) {
    println!("scene {}, t_end = {} s", wp.scene, readable(wp.t_end));
    println!("reference: {}", wp.reference.description);
    if wp.reference.from_cache {
        println!("(reference loaded from the cache in --out)");
    }
    println!(
        "{:<26} {:>12} {:>12} {:>6}",
        "method", "stable dt", "start dt", "points"
    );
    for s in &wp.starts {
        println!(
            "{:<26} {:>12} {:>12} {:>6}{}",
            s.method,
            s.stable_dt,
            readable(s.start_dt),
            s.points,
            if s.stopped_early {
                "  stopped early (budget)"
            } else {
                ""
            }
        );
    }
    println!(
        "\n{:<26} {:>11} {:>9} {:>11} {:>11} {:>10}",
        "method", "dt (s)", "steps", "error (m)", "energy err", "time (s)"
    );
    let num = |v: Option<f64>| v.map_or("-".to_string(), readable);
    for p in &wp.points {
        let note = match (p.diverged, p.resolved) {
            (true, _) => "  diverged",
            (false, false) => "  below the reference's resolution",
            _ => "",
        };
        let tol = p.rtol.map_or(String::new(), |t| {
            format!("  rtol = atol = {}, dt is the mean step", readable(t))
        });
        println!(
            "{:<26} {:>11} {:>9} {:>11} {:>11} {:>10}{note}{tol}",
            p.method,
            readable(p.dt),
            p.steps,
            num(p.error),
            num(p.energy_error),
            readable(p.seconds)
        );
    }
    println!("\n{}", cheapest_markdown(&wp.points_file()));
}

/// The numeric flags, checked before any work.
fn check_numbers(args: &WorkPrecisionArgs) -> Result<()> {
    if !(args.budget.is_finite() && args.budget > 0.0) {
        bail!(
            "--budget must be a positive finite number of seconds, got {}",
            args.budget
        );
    }
    if !(args.reference_budget.is_finite() && args.reference_budget > 0.0) {
        bail!(
            "--reference-budget must be a positive finite number of seconds, got {}",
            args.reference_budget
        );
    }
    if args.repeats == 0 {
        bail!("--repeats must be a whole number >= 1, got 0");
    }
    if let Some(t) = args.t_end {
        crate::run::positive("--t-end", t)?;
    }
    Ok(())
}

/// `timestep work-precision`.
pub fn work_precision(args: &WorkPrecisionArgs) -> Result<()> {
    let (methods, pairs) = methods(&args.method)?;
    check_numbers(args)?;
    let scene = load_scene(&args.scene)?;
    let opts = SweepOptions {
        t_end: args.t_end,
        budget: args.budget,
        repeats: args.repeats,
        cache_dir: args.out.clone(),
        reference: ReferenceOptions {
            budget: args.reference_budget,
            max_halvings: args.reference_halvings,
            ..ReferenceOptions::default()
        },
        pairs,
        max_steps: args.work.max_steps,
        // The searches are part of the bound above: the same limit.
        measure: timestep_stability::MeasureOptions {
            max_search_steps: args.work.max_steps,
            ..SweepOptions::default().measure
        },
        ..SweepOptions::default()
    };
    // The work, bounded before any (and before --out is created).
    let work = format!("work-precision of {}", scene.name);
    timestep_precision::sweep_bound(&scene, &methods, &opts)
        .and_then(|b| b.check(&work, opts.max_steps))
        .map_err(|e| crate::work::refuse_work(e, "lower --t-end or ", &work))?;
    if let Some(dir) = &args.out {
        writable(dir)?;
    }
    let bar = std::io::stderr().is_terminal().then(|| {
        let pair_points = opts.pairs.len() * opts.tolerances.len().min(opts.points);
        let b = indicatif::ProgressBar::new((methods.len() * opts.points + pair_points) as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} points  {msg}")
                .expect("a fixed, valid template"),
        );
        b
    });
    let mut on_progress = |p: Progress| {
        if let Some(b) = &bar {
            match p {
                Progress::StableDt => b.set_message("measuring stable dt per method"),
                Progress::Reference => b.set_message("reference (rk4, dt vs dt/2)"),
                Progress::Point(p) => {
                    b.inc(1);
                    b.set_message(format!("{} at dt {} s", p.method, readable(p.dt)));
                }
            }
        }
    };
    let wp = sweep_with_progress(&scene, &methods, &opts, &mut on_progress)
        .with_context(|| format!("work-precision of {}", scene.name))?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    if let Some(dir) = &args.out {
        write_outputs(&wp, dir)?;
    }
    if args.json {
        println!("{}", wp.points_file().to_json());
    } else {
        print_tables(&wp);
        if let Some(dir) = &args.out {
            println!(
                "wrote work-precision.svg, error-vs-dt.svg, points.json, cheapest.md to {}",
                dir.display()
            );
        }
    }
    Ok(())
}
