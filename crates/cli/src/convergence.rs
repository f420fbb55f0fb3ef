//! `timestep convergence`: observed order from runs at dt = dt-max / 2^i (default 2^-4 ... 2^-8
//! s), and whether those points are in the asymptotic range.
use crate::run::{execute, load_scene, Check, Checked};
use crate::whole_number::WholeNumber;
use anyhow::{bail, Context, Result};
use clap::Args;
use serde::Serialize;
use timestep_charts::number_format::readable;
use timestep_scenes::Scene;

/// Arguments of `timestep convergence`.
#[derive(Args, Debug)]
pub struct ConvergenceArgs {
    /// A built-in scene or a TOML file.
    #[arg(long)]
    scene: String,
    /// Method name (see `timestep methods`; any case, `_` for `-`).
    #[arg(long, value_parser = crate::method_name::MethodName(false))]
    method: String,
    /// The coarsest step of the sweep (s, or a fraction such as 1/16).
    #[arg(long = "dt-max", allow_hyphen_values = true, default_value_t = DTS[0],
        value_parser = Checked(Check::Seconds("--dt-max")))]
    dt_max: f64,
    /// Halvings of --dt-max: the sweep runs at dt-max / 2^i for i = 0 ... halvings (at least 1).
    #[arg(long, default_value_t = DTS.len() - 1, allow_hyphen_values = true, value_parser = WholeNumber("--halvings"))]
    halvings: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    work: crate::work::MaxSteps,
}

/// The default sweep's step sizes: 2^-4 ... 2^-8 s.
pub const DTS: [f64; 5] = [0.0625, 0.03125, 0.015625, 0.0078125, 0.00390625];

/// Step of the reference run for scenes without a known answer: RK4 at 2^-12 s (or 1/16 of
/// the sweep's finest step, if that is smaller).
pub const REFERENCE_DT: f64 = 1.0 / 4096.0;

/// Pairwise orders that spread over more than this are not in the asymptotic range.
pub const ORDER_SPREAD: f64 = 0.3;

/// A finest error within this factor of the reference's own check is not in the asymptotic
/// range: the error measured is partly the reference's.
pub const CHECK_MARGIN: f64 = 100.0;

#[derive(Serialize)]
struct ConvergenceJson {
    scene: String,
    method: String,
    t_end: f64,
    reference: String,
    /// The reference's own error estimate (m): RK4 at its dt against RK4 at twice it, or the
    /// round-off of a known answer.
    reference_check: f64,
    dts: Vec<f64>,
    errors: Vec<Option<f64>>,
    orders: Vec<Option<f64>>,
    observed_order: Option<f64>,
    /// False when the pairwise orders spread over more than 0.3 or the finest error is within
    /// 100x of `reference_check`; `asymptotic_notes` says which.
    asymptotic: bool,
    asymptotic_notes: Vec<String>,
}

/// Largest distance between corresponding particles (m).
fn max_distance(a: &[f64], b: &[f64]) -> f64 {
    a.chunks(3)
        .zip(b.chunks(3))
        .map(|(p, q)| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max)
}

/// Least-squares slope of ln(error) against ln(dt) over the finite points.
pub fn fit_order(dts: &[f64], errors: &[Option<f64>]) -> Option<f64> {
    let pts: Vec<(f64, f64)> = dts
        .iter()
        .zip(errors)
        .filter_map(|(&d, e)| e.filter(|e| *e > 0.0).map(|e| (d.ln(), e.ln())))
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    Some(sxy / sxx)
}

/// The sweep's steps: `dt_max / 2^i`, i = 0 ... `halvings` (exact: halving is exact in f64).
fn sweep_dts(dt_max: f64, halvings: usize) -> Vec<f64> {
    (0..=halvings)
        .map(|i| dt_max * 0.5f64.powi(i as i32))
        .collect()
}

/// Every run's steps counted before the first (the method's times its `iterations` per
/// step, for xpbd and projective dynamics), refused over `max_steps`.
fn check_work(
    scene: &Scene,
    dts: &[f64],
    reference_dts: &[f64],
    iterations: Option<usize>,
    max_steps: usize,
) -> Result<()> {
    let t_end = scene.t_end;
    let mut total = 0usize;
    for dt in reference_dts {
        let steps = crate::work::run_steps(scene.initial.t, t_end, *dt, None, max_steps)?;
        total = total.saturating_add(steps);
    }
    for dt in dts {
        let steps = crate::work::run_steps(scene.initial.t, t_end, *dt, iterations, max_steps)?;
        total = total.saturating_add(steps.saturating_mul(iterations.unwrap_or(1)));
    }
    if total > max_steps {
        bail!(
            "the sweep needs {total} steps in all ({} runs to t_end = {t_end} s), more than --max-steps {max_steps}; raise --max-steps",
            dts.len() + reference_dts.len()
        );
    }
    Ok(())
}

/// The reference positions at t_end, what they are, and their own check (m).
fn reference(
    scene: &Scene,
    reference_dt: f64,
    max_steps: usize,
) -> Result<(Vec<f64>, String, f64)> {
    let t_end = scene.t_end;
    if let Some(answer) = scene.known_answer {
        let x = answer.positions(t_end);
        let size = x.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let roundoff = 16.0 * f64::EPSILON * size;
        return Ok((x, format!("known answer at t = {t_end} s"), roundoff));
    }
    let rk4 = timestep_integrators::by_name("rk4")?;
    let mut finals = Vec::new();
    for dt in [reference_dt, 2.0 * reference_dt] {
        let r = execute(scene, rk4.as_ref(), dt, t_end, None, false, max_steps)?;
        if r.diverged {
            bail!(
                "the RK4 reference run at dt = {dt} s diverged on {}",
                scene.name
            );
        }
        finals.push(r.final_x);
    }
    let check = max_distance(&finals[0], &finals[1]);
    let x = finals.swap_remove(0);
    Ok((x, format!("rk4 at dt = {reference_dt} s"), check))
}

/// Why the points are not in the asymptotic range (empty when they are).
fn asymptotic_notes(orders: &[Option<f64>], errors: &[Option<f64>], check: f64) -> Vec<String> {
    let mut notes = Vec::new();
    let finite: Vec<f64> = orders.iter().flatten().copied().collect();
    let (lo, hi) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &o| {
            (l.min(o), h.max(o))
        });
    if finite.len() >= 2 && hi - lo > ORDER_SPREAD {
        notes.push(format!(
            "the pairwise orders spread from {} to {}, more than {ORDER_SPREAD} (a smaller --dt-max starts nearer the range)",
            readable(lo),
            readable(hi)
        ));
    }
    if finite.len() < 2 {
        notes.push(format!(
            "{} pairwise order(s): too few to check that they agree (a smaller --dt-max or more --halvings)",
            finite.len()
        ));
    }
    if let Some(Some(finest)) = errors.last() {
        if *finest < CHECK_MARGIN * check {
            notes.push(format!(
                "the finest error {} m is within {CHECK_MARGIN}x of the reference's own check {} m (fewer --halvings stop above it)",
                readable(*finest),
                readable(check)
            ));
        }
    }
    notes
}

/// `timestep convergence`.
pub fn convergence(args: &ConvergenceArgs) -> Result<()> {
    let scene = load_scene(&args.scene)?;
    let method = timestep_integrators::by_name(&args.method).context("--method")?;
    let (t_end, max_steps) = (scene.t_end, args.work.max_steps);
    let dts = sweep_dts(args.dt_max, args.halvings);
    let finest = dts[dts.len() - 1];
    let reference_dt = REFERENCE_DT.min(finest / 16.0);
    let reference_dts = match scene.known_answer {
        Some(_) => vec![],
        None => vec![reference_dt, 2.0 * reference_dt],
    };
    check_work(&scene, &dts, &reference_dts, method.iterations(), max_steps)?;
    let (reference, label, check) = reference(&scene, reference_dt, max_steps)?;
    let mut errors = Vec::new();
    for &dt in &dts {
        let r = execute(&scene, method.as_ref(), dt, t_end, None, false, max_steps)?;
        errors.push((!r.diverged).then(|| max_distance(&r.final_x, &reference)));
    }
    let orders: Vec<Option<f64>> = errors
        .windows(2)
        .map(|w| match (w[0], w[1]) {
            (Some(a), Some(b)) if a > 0.0 && b > 0.0 => Some((a / b).log2()),
            _ => None,
        })
        .collect();
    let notes = asymptotic_notes(&orders, &errors, check);
    let result = ConvergenceJson {
        scene: scene.name.clone(),
        method: args.method.clone(),
        t_end,
        reference: label,
        reference_check: check,
        observed_order: fit_order(&dts, &errors),
        dts,
        errors,
        orders,
        asymptotic: notes.is_empty(),
        asymptotic_notes: notes,
    };
    if args.json {
        println!("{}", serde_json::to_string(&result)?);
    } else {
        print_table(&result);
    }
    Ok(())
}

/// The sweep as a table: error and order per dt, then the fitted order.
fn print_table(result: &ConvergenceJson) {
    println!(
        "{} on {} to t = {} s, error against {}",
        result.method,
        result.scene,
        readable(result.t_end),
        result.reference
    );
    println!("{:>12}  {:>14}  {:>8}", "dt (s)", "error (m)", "order");
    for (i, dt) in result.dts.iter().enumerate() {
        let e = result.errors[i].map_or("diverged".into(), readable);
        let o = if i == 0 {
            String::new()
        } else {
            result.orders[i - 1].map_or("-".into(), readable)
        };
        println!("{:>12}  {e:>14}  {o:>8}", readable(*dt));
    }
    match result.observed_order {
        Some(p) => println!("observed order (least-squares slope): {}", readable(p)),
        None => println!("observed order: not enough stable runs"),
    }
    if !result.asymptotic {
        println!(
            "not in the asymptotic range: {}; the observed order is not the method's yet",
            result.asymptotic_notes.join("; ")
        );
    }
}
