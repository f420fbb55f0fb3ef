//! `timestep dt-limit`: the largest stable step of a scene per method, predicted and measured.
use crate::run::load_scene;
use crate::stability::{limit_json, select_methods};
use anyhow::{Context, Result};
use clap::Args;
use serde::Serialize;
use serde_json::Value;
use std::io::IsTerminal;
use timestep_charts::number_format::readable;
use timestep_stability::{
    dt_limits, DtLimitReport, Limit, MeasureOptions, RunCheck, StabilityError,
};

/// Arguments of `timestep dt-limit`.
#[derive(Args, Debug)]
pub struct DtLimitArgs {
    /// A built-in scene (oscillator, damped-oscillator, pendulum, chain-N, cloth-N) or a TOML file.
    #[arg(long)]
    scene: String,
    /// Method name (see `timestep methods`), or `all`.
    #[arg(long, default_value = "all", value_parser = crate::method_name::MethodName(true))]
    method: String,
    /// Horizon of each classification run in periods of the fastest mode (at least t_end).
    #[arg(long, allow_hyphen_values = true, default_value_t = MeasureOptions::default().periods)]
    periods: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    work: crate::work::MaxSteps,
}

/// How many springs and particles are named as limiting.
const NAMED: usize = 5;

#[derive(Serialize)]
struct DtLimitJson {
    scene: String,
    method: &'static str,
    dt_predicted: Value,
    dt_measured: Value,
    gershgorin_dt: Value,
    ratio: Option<f64>,
    omega_max: f64,
    zeta: f64,
    limiting_springs: Vec<usize>,
    limiting_particles: Vec<usize>,
    runs: usize,
}

fn to_json(r: &DtLimitReport) -> Vec<DtLimitJson> {
    r.methods
        .iter()
        .map(|m| DtLimitJson {
            scene: r.scene.clone(),
            method: m.method,
            dt_predicted: limit_json(m.dt_predicted),
            dt_measured: limit_json(m.dt_measured),
            gershgorin_dt: limit_json(m.gershgorin_dt),
            ratio: m.ratio,
            omega_max: r.analysis.omega_max,
            zeta: r.analysis.zeta,
            limiting_springs: r.analysis.limiting_springs(NAMED),
            limiting_particles: r.analysis.limiting_particles(NAMED),
            runs: m.measured.runs,
        })
        .collect()
}

fn cell(l: Limit) -> String {
    match l {
        Limit::Finite(0.0) => "0".into(),
        Limit::Finite(v) => readable(v),
        Limit::Infinite => "inf".into(),
        Limit::NotApplicable => "n/a".into(),
    }
}

fn print_table(r: &DtLimitReport) {
    let a = &r.analysis;
    println!(
        "scene {}: fastest mode w = {} rad/s, zeta = {} ({} free dof); classification horizon {} s",
        r.scene,
        readable(a.omega_max),
        readable(a.zeta),
        a.dim,
        readable(r.horizon)
    );
    let shares = |v: &[timestep_stability::Share]| {
        v.iter()
            .take(NAMED)
            .map(|s| format!("{} ({:.0}%)", s.index, 100.0 * s.share))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("limiting springs:   {}", shares(&a.springs));
    println!("limiting particles: {}", shares(&a.particles));
    if let Some((idx, w)) = a.stiffest_spring {
        println!(
            "Gershgorin bound w <= {} rad/s (particle {}); stiffest spring {} alone: w = {} rad/s",
            readable(a.gershgorin_omega),
            a.gershgorin_particle.map_or("-".into(), |p| p.to_string()),
            idx,
            readable(w)
        );
    }
    println!(
        "{:<26} {:>12} {:>12} {:>12} {:>7}",
        "method", "predicted", "measured", "gershgorin", "ratio"
    );
    for m in &r.methods {
        println!(
            "{:<26} {:>12} {:>12} {:>12} {:>7}",
            m.method,
            cell(m.dt_predicted),
            cell(m.dt_measured),
            cell(m.gershgorin_dt),
            m.ratio.map_or("-".into(), readable)
        );
    }
    println!("(seconds; inf: no limit, 0: unstable at every dt; see docs/stability.md)");
}

/// `timestep dt-limit`.
pub fn dt_limit(args: &DtLimitArgs) -> Result<()> {
    let scene = load_scene(&args.scene)?;
    scene
        .system
        .validate_state(&scene.initial)
        .context("initial state")?;
    let methods = select_methods(&args.method)?;
    if !(args.periods.is_finite() && args.periods > 0.0) {
        anyhow::bail!("--periods must be a positive number, got {}", args.periods);
    }
    let options = MeasureOptions {
        periods: args.periods,
        max_search_steps: args.work.max_steps,
        ..MeasureOptions::default()
    };
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new_spinner();
        b.set_message(format!("bisecting {} method(s)", methods.len()));
        b
    });
    let on_run = |method: &str, c: &RunCheck| {
        if let Some(b) = &bar {
            b.inc(1);
            b.set_message(format!(
                "{method}: dt {} s {}",
                readable(c.dt),
                if c.stable() { "stable" } else { "unstable" }
            ));
        }
    };
    let result = dt_limits(&scene, &methods, &options, &on_run);
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let report = match result {
        Err(StabilityError::TooManySteps { steps, limit, .. }) => anyhow::bail!(
            "dt limits of {}: the search may take up to {} steps, more than --max-steps {limit}; lower --periods or raise --max-steps",
            scene.name,
            timestep_integrators::readable_number(steps)
        ),
        r => r.with_context(|| format!("dt limits of {}", scene.name))?,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&to_json(&report))?);
    } else {
        print_table(&report);
    }
    Ok(())
}
