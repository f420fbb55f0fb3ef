//! `timestep advise`: which method, with how many substeps per frame, steps a scene most
//! cheaply, and why every other candidate loses (docs/advice.md).
use crate::run::load_scene;
use crate::stability::limit_json;
use anyhow::{bail, Context, Result};
use clap::Args;
use serde::Serialize;
use serde_json::Value;
use timestep_advice::{
    advise, default_tolerance, limit_text, Advice, AdviceError, AdviceOptions, DEFAULT_FRAME,
};
use timestep_charts::number_format::readable;
use timestep_precision::PrecisionError;

/// Arguments of `timestep advise`.
#[derive(Args, Debug)]
pub struct AdviseArgs {
    /// A built-in scene (oscillator, damped-oscillator, pendulum, chain-N, cloth-N) or a TOML file.
    #[arg(long)]
    scene: String,
    /// Frame time (s, or a fraction such as 1/24), stepped as equal substeps.
    #[arg(long, allow_hyphen_values = true, default_value_t = DEFAULT_FRAME, value_parser = crate::seconds::Seconds("--frame"))]
    frame: f64,
    /// Largest position error (m) at the scene's t_end against a converged reference; every
    /// candidate it ranks usable is checked with a run to that time, those that miss are
    /// listed with their error. Default: 1% of the diagonal of the scene's initial bounding
    /// box.
    #[arg(long, allow_hyphen_values = true)]
    tolerance: Option<f64>,
    /// Measure the step costs again and replace the cached ones (docs/advice.md, "What is
    /// cached"; the cache folder is $TIMESTEP_CACHE_DIR, else ~/.cache/timestep).
    #[arg(long)]
    recalibrate: bool,
    /// Print every candidate as JSON instead of the table.
    #[arg(long)]
    json: bool,
    /// Instead of the advice: the frame-budget table at 60 frames per second for these CPU
    /// budgets per frame (ms, comma-separated, e.g. 1,4,16): what each method (symplectic
    /// Euler, XPBD, backward Euler, linearized backward Euler, projective dynamics) does
    /// within each budget, judged by its error at 0.5 s, max spring strain and kinetic
    /// energy against an RK4 reference (docs/benchmarks.md, "Frame budget"). Runs every
    /// candidate for 2 s of scene time: minutes on cloth-64.
    #[arg(long = "budget-ms", value_delimiter = ',', num_args = 1..)]
    budget_ms: Option<Vec<f64>>,
    #[command(flatten)]
    work: crate::work::MaxSteps,
}

/// `advise --budget-ms`: the frame-budget table of `scene`.
fn budget_command(
    scene: &timestep_scenes::Scene,
    args: &AdviseArgs,
    budgets: &[f64],
) -> Result<()> {
    if let Some(bad) = budgets.iter().find(|b| !(b.is_finite() && **b > 0.0)) {
        bail!("--budget-ms must be finite numbers > 0 ms, got {bad}");
    }
    if (args.frame - DEFAULT_FRAME).abs() > 1e-15 || args.tolerance.is_some() {
        bail!("--budget-ms measures at 60 frames per second with its own measures: it takes neither --frame nor --tolerance");
    }
    let candidates = timestep_precision::scene_candidates(scene);
    let work = format!("frame budget of {}", scene.name);
    timestep_precision::frame_budget_bound(scene, &candidates)
        .check(&work, args.work.max_steps)
        .map_err(|e| crate::work::refuse_work(e, "", &work))?;
    let verbose = !args.json && std::io::IsTerminal::is_terminal(&std::io::stderr());
    let table = timestep_precision::frame_budget(scene, &candidates, budgets, &mut |e| {
        if verbose {
            eprintln!("  {}: {} ms/frame", e.label, readable(e.ms_per_frame));
        }
    })
    .with_context(|| format!("frame budget of {}", scene.name))?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&table)?);
    } else {
        print!("{}", timestep_precision::frame_budget_markdown(&table));
    }
    Ok(())
}

#[derive(Serialize)]
struct CandidateJson {
    rank: usize,
    method: &'static str,
    kind: &'static str,
    order: u32,
    substeps: usize,
    dt: f64,
    stable_dt: Value,
    /// The limit measured by dt-limit's search up to frame / safety ("inf": stable up to
    /// there), `null` when not measured.
    measured_dt: Option<Value>,
    /// Which limit set the substeps: "measured" or "predicted".
    limit_source: &'static str,
    confirmed: Option<bool>,
    step_seconds: Option<f64>,
    cost_per_simulated_second: Option<f64>,
    /// Spread of the step-cost samples over their median (information: ties do not use it).
    cost_noise: Option<f64>,
    /// Measured wall time of the candidate's accuracy run per simulated second
    /// (information only, not the ranking key; `null` when no run was made).
    measured_seconds_per_simulated_second: Option<f64>,
    verdict: &'static str,
    why: String,
    /// Position error (m) at `accuracy_t_end` against the reference (with a tolerance).
    measured_error: Option<f64>,
    /// Energy the integrator changed over the ledger run (J), when one was made.
    energy_numerical_j: Option<f64>,
    /// Energy the physical damping took out over that run (J).
    energy_damping_j: Option<f64>,
    /// Length of that run (s).
    energy_t_end: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<Option<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    energy_change: Option<Option<f64>>,
}

#[derive(Serialize)]
struct AdviceJson {
    scene: String,
    frame: f64,
    tolerance: Option<f64>,
    /// "given" (--tolerance) or "default" (1% of the initial bounding-box diagonal).
    tolerance_source: &'static str,
    safety: f64,
    omega_max: f64,
    zeta: f64,
    limiting_springs: Vec<usize>,
    reference: Option<String>,
    /// The reference's check difference (m), added to each error before the comparison.
    reference_check_difference: Option<f64>,
    /// End time (s) of the accuracy runs, with a tolerance.
    accuracy_t_end: Option<f64>,
    recommendation: Option<&'static str>,
    /// The recommendation and the candidates tied with it (costs within the measured noise),
    /// `null` when there is no tie.
    tie: Option<Vec<&'static str>>,
    recommendation_line: String,
    candidates: Vec<CandidateJson>,
}

fn to_json(a: &Advice, source: &'static str) -> AdviceJson {
    let checked = a.tolerance.is_some();
    AdviceJson {
        scene: a.scene.clone(),
        frame: a.frame,
        tolerance: a.tolerance,
        tolerance_source: source,
        safety: a.safety,
        omega_max: a.analysis.omega_max,
        zeta: a.analysis.zeta,
        limiting_springs: a.limiting_springs.clone(),
        reference: a.accuracy.as_ref().map(|c| c.reference.description.clone()),
        reference_check_difference: a.accuracy.as_ref().map(|c| c.reference.check_difference),
        accuracy_t_end: a.accuracy.as_ref().map(|c| c.t_end),
        recommendation: a.recommendation().map(|c| c.method),
        tie: a
            .recommendation()
            .filter(|_| !a.ties().is_empty())
            .map(|r| {
                let tied = a.ties().into_iter().map(|t| t.method);
                std::iter::once(r.method).chain(tied).collect()
            }),
        recommendation_line: a.recommendation_line(),
        candidates: a
            .candidates
            .iter()
            .map(|c| CandidateJson {
                rank: c.rank,
                method: c.method,
                kind: c.kind.as_str(),
                order: c.order,
                substeps: c.substeps,
                dt: c.dt,
                stable_dt: limit_json(c.stable_dt),
                measured_dt: c.measured_dt.map(limit_json),
                limit_source: c.limit_source().as_str(),
                confirmed: c.confirmation.as_ref().map(|k| k.stable),
                step_seconds: c.step_seconds,
                cost_per_simulated_second: c.cost_per_simulated_second,
                cost_noise: c.cost_noise,
                measured_seconds_per_simulated_second: c.run.map(|r| r.seconds / r.t_end),
                verdict: c.verdict.as_str(),
                why: c.why.clone(),
                measured_error: c.accuracy.map(|x| x.error),
                energy_numerical_j: c.energy.map(|e| e.numerical_j),
                energy_damping_j: c.energy.map(|e| e.damping_j),
                energy_t_end: c.energy.map(|e| e.t_end),
                error: checked.then(|| c.accuracy.map(|x| x.error)),
                energy_change: checked.then(|| c.accuracy.map(|x| x.energy_change)),
            })
            .collect(),
    }
}

fn print_table(a: &Advice, source: &str) {
    println!(
        "scene {}: fastest mode w = {} rad/s, zeta = {}; limiting springs {:?}",
        a.scene,
        readable(a.analysis.omega_max),
        readable(a.analysis.zeta),
        a.limiting_springs
    );
    print!(
        "frame {} s, safety {}",
        readable(a.frame),
        readable(a.safety)
    );
    match &a.accuracy {
        Some(check) => println!(
            ", tolerance {} m ({source}) at t = {} s\nreference: {}\nwithin the tolerance: \
             error + reference check ({} m) <= {} m",
            readable(check.tolerance),
            readable(check.t_end),
            check.reference.description,
            readable(check.reference.check_difference),
            readable(check.tolerance)
        ),
        None => println!(", no tolerance (stability and cost decide)"),
    }
    let checked = a.tolerance.is_some();
    print!(
        "{:>4} {:<26} {:>8} {:>11} {:>11} {:>11} {:>11} {:>11}",
        "rank", "method", "substeps", "dt", "predicted", "measured", "step s", "s/sim s"
    );
    if checked {
        print!(" {:>10}", "error m");
    }
    println!("  verdict: why");
    let num = |x: Option<f64>| x.map_or("-".into(), readable);
    for c in &a.candidates {
        let measured = c.measured_dt.map_or("-".into(), |l| {
            limit_text(l).trim_end_matches(" s").to_string()
        });
        print!(
            "{:>4} {:<26} {:>8} {:>11} {:>11} {:>11} {:>11} {:>11}",
            c.rank,
            c.method,
            c.substeps,
            readable(c.dt),
            limit_text(c.stable_dt).trim_end_matches(" s"),
            measured,
            num(c.step_seconds),
            num(c.cost_per_simulated_second)
        );
        if checked {
            print!(" {:>10}", num(c.accuracy.map(|x| x.error)));
        }
        println!("  {}: {}", c.verdict.as_str(), c.why);
    }
    println!("{}", a.recommendation_line());
}

/// `timestep advise`.
pub fn advise_command(args: &AdviseArgs) -> Result<()> {
    let scene = load_scene(&args.scene)?;
    if let Some(budgets) = &args.budget_ms {
        return budget_command(&scene, args, budgets);
    }
    if let Some(value) = args.tolerance.filter(|t| !(t.is_finite() && *t > 0.0)) {
        bail!("--tolerance must be a finite number > 0 m, got {value}");
    }
    let (tolerance, source) = match args.tolerance {
        Some(t) => (t, "given"),
        None => (default_tolerance(&scene), "default"),
    };
    let options = AdviceOptions {
        frame: args.frame,
        tolerance: Some(tolerance),
        max_steps: args.work.max_steps,
        cache_dir: cache_dir(),
        recalibrate: args.recalibrate,
        ..AdviceOptions::default()
    };
    let advice = match advise(&scene, &options) {
        Err(AdviceError::InvalidFrame { value }) => {
            bail!("--frame must be a finite number > 0 s, got {value}")
        }
        Err(AdviceError::InvalidTolerance { value }) => {
            bail!("--tolerance must be a finite number > 0 m, got {value}")
        }
        Err(e @ AdviceError::ToleranceBelowResolution { .. }) => {
            bail!("{e}: give a --tolerance of at least that")
        }
        Err(AdviceError::Precision(e @ PrecisionError::TooManySteps { .. })) => {
            return Err(crate::work::refuse_work(
                e,
                "use a longer --frame, a larger --tolerance or ",
                "",
            ))
        }
        r => r.with_context(|| format!("advice for {}", scene.name))?,
    };
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&to_json(&advice, source))?
        );
    } else if args.tolerance.is_some() {
        print_table(&advice, source);
    } else {
        print_table(&advice, "default: 1% of the initial bounding-box diagonal");
    }
    Ok(())
}

/// The advice's cache folder: `$TIMESTEP_CACHE_DIR`, else `$XDG_CACHE_HOME/timestep`, else
/// `~/.cache/timestep`; none when neither is set (or `TIMESTEP_CACHE_DIR` is empty).
fn cache_dir() -> Option<std::path::PathBuf> {
    let var = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty());
    if let Some(dir) = std::env::var_os("TIMESTEP_CACHE_DIR") {
        return (!dir.is_empty()).then(|| dir.into());
    }
    let home = var("XDG_CACHE_HOME")
        .map(std::path::PathBuf::from)
        .or_else(|| var("HOME").map(|h| std::path::Path::new(&h).join(".cache")));
    home.map(|h| h.join("timestep"))
}
