//! `timestep convergence`: observed order from runs at dt = 2^-4 ... 2^-8 s.
use crate::run::{execute, load_scene};
use anyhow::{bail, Context, Result};
use clap::Args;
use serde::Serialize;

/// Arguments of `timestep convergence`.
#[derive(Args, Debug)]
pub struct ConvergenceArgs {
    /// A built-in scene or a TOML file.
    #[arg(long)]
    scene: String,
    /// Method name (see `timestep methods`; any case, `_` for `-`).
    #[arg(long, value_parser = crate::method_name::MethodName(false))]
    method: String,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    work: crate::work::MaxSteps,
}

/// The sweep's step sizes: 2^-4 ... 2^-8 s.
pub const DTS: [f64; 5] = [0.0625, 0.03125, 0.015625, 0.0078125, 0.00390625];

/// Step of the reference run for scenes without a known answer: RK4 at 2^-12 s.
pub const REFERENCE_DT: f64 = 1.0 / 4096.0;

#[derive(Serialize)]
struct ConvergenceJson {
    scene: String,
    method: String,
    t_end: f64,
    reference: String,
    dts: Vec<f64>,
    errors: Vec<Option<f64>>,
    orders: Vec<Option<f64>>,
    observed_order: Option<f64>,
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

/// `timestep convergence`.
pub fn convergence(args: &ConvergenceArgs) -> Result<()> {
    let scene = load_scene(&args.scene)?;
    let method = timestep_integrators::by_name(&args.method).context("--method")?;
    let t_end = scene.t_end;
    let max_steps = args.work.max_steps;
    // The whole sweep's work, counted before the first run.
    let reference_dt = scene.known_answer.is_none().then_some(REFERENCE_DT);
    let mut total = 0usize;
    for dt in reference_dt.iter().chain(&DTS) {
        let steps = crate::work::run_steps(scene.initial.t, t_end, *dt, max_steps)?;
        total = total.saturating_add(steps);
    }
    if total > max_steps {
        bail!(
            "the sweep needs {total} steps in all ({} runs to t_end = {t_end} s), more than --max-steps {max_steps}; raise --max-steps",
            DTS.len() + reference_dt.iter().count()
        );
    }
    let (reference, label) = match scene.known_answer {
        Some(answer) => (
            answer.positions(t_end),
            format!("known answer at t = {t_end} s"),
        ),
        None => {
            let rk4 = timestep_integrators::by_name("rk4")?;
            let r = execute(
                &scene,
                rk4.as_ref(),
                REFERENCE_DT,
                t_end,
                None,
                false,
                max_steps,
            )?;
            if r.diverged {
                bail!(
                    "the RK4 reference run at dt = {REFERENCE_DT} s diverged on {}",
                    scene.name
                );
            }
            (r.final_x, format!("rk4 at dt = {REFERENCE_DT} s"))
        }
    };
    let mut errors = Vec::new();
    for &dt in &DTS {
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
    let result = ConvergenceJson {
        scene: scene.name.clone(),
        method: args.method.clone(),
        t_end,
        reference: label,
        dts: DTS.to_vec(),
        observed_order: fit_order(&DTS, &errors),
        errors,
        orders,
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
        result.method, result.scene, result.t_end, result.reference
    );
    println!("{:>12}  {:>14}  {:>8}", "dt (s)", "error (m)", "order");
    for (i, dt) in result.dts.iter().enumerate() {
        let e = result.errors[i].map_or("diverged".into(), |e| format!("{e:.6e}"));
        let o = if i == 0 {
            String::new()
        } else {
            result.orders[i - 1].map_or("-".into(), |o| format!("{o:.3}"))
        };
        println!("{dt:>12}  {e:>14}  {o:>8}");
    }
    match result.observed_order {
        Some(p) => println!("observed order (least-squares slope): {p:.3}"),
        None => println!("observed order: not enough stable runs"),
    }
}
