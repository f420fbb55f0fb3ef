//! Where methods fail: the cloth at dt = 1/60 s, and a stiff spring that sets the step.
use super::energy::{all_methods, energy_lines, energy_window};
use super::{scene, Context, Section};
use crate::html::{captioned_table, command, escape, figure, run_command};
use crate::numbers::{format_number, LimitValue, RoundOff, TableFormat};
use crate::ReportError;
use serde::Serialize;
use timestep_charts::{plot_lines, LineChart};
use timestep_integrators::by_name;
use timestep_stability::{analyse, predicted_dt};

/// One method's run on the cloth at the frame step.
#[derive(Debug, Clone, Serialize)]
pub struct FailureRow {
    /// Method name.
    pub method: &'static str,
    /// First step that met the divergence rule.
    pub diverged_step: Option<usize>,
    /// Why: `energy`, `non-finite`, `step failed`, or `-`.
    pub reason: &'static str,
    /// Largest energy seen (J).
    pub energy_max: f64,
}

/// The stiff-spring scene of docs/stability.md.
#[derive(Debug, Clone, Serialize)]
pub struct StiffSpring {
    /// The scene it modifies.
    pub scene: &'static str,
    /// Index of the stiffened spring in `Scene::springs`.
    pub spring: usize,
    /// Its two particles.
    pub particles: [usize; 2],
    /// Its stiffness (N/m), 100x the others.
    pub k: f64,
    /// `limiting_springs` of the mode analysis, most important first.
    pub limiting_springs: Vec<usize>,
    /// `limiting_particles`.
    pub limiting_particles: Vec<usize>,
    /// Fastest mode before and after (rad/s).
    pub omega_max: [f64; 2],
    /// Symplectic Euler's predicted limit before and after (s).
    pub symplectic_euler_dt: [LimitValue; 2],
}

/// The section's figures.
#[derive(Debug, Clone, Serialize)]
pub struct FailureSummary {
    /// Scene name.
    pub scene: &'static str,
    /// The step (s).
    pub dt: f64,
    /// Energy chart file.
    pub chart: &'static str,
    /// Per method.
    pub rows: Vec<FailureRow>,
    /// The stiff spring.
    pub stiff: StiffSpring,
}

fn stiff_spring(name: &'static str) -> Result<StiffSpring, ReportError> {
    let mut s = scene(name)?;
    let n: usize = name.trim_start_matches("cloth-").parse().unwrap_or(16);
    let (a, b) = (n / 2 - 1 + n * (n / 2 - 1), n / 2 + n * (n / 2 - 1)); // an interior structural spring along x
    let spring = s
        .springs
        .iter()
        .position(|sp| (sp.i, sp.j) == (a, b) || (sp.i, sp.j) == (b, a))
        .unwrap_or(0);
    let plain = analyse(&s)?;
    let k = 100.0 * s.springs[spring].k;
    s.springs[spring].k = k;
    s.system = s.build_system().map_err(|source| ReportError::Scene {
        name: name.to_string(),
        source,
    })?;
    let stiff = analyse(&s)?;
    let se = by_name("symplectic-euler")?;
    Ok(StiffSpring {
        scene: name,
        spring,
        particles: [a, b],
        k,
        limiting_springs: stiff.limiting_springs(3),
        limiting_particles: stiff.limiting_particles(2),
        omega_max: [plain.omega_max, stiff.omega_max],
        symplectic_euler_dt: [
            predicted_dt(se.as_ref(), plain.omega_max, plain.zeta)?.into(),
            predicted_dt(se.as_ref(), stiff.omega_max, stiff.zeta)?.into(),
        ],
    })
}

/// Run every method on the cloth at the frame step; analyse the stiff spring.
pub fn build(ctx: &Context) -> Result<(FailureSummary, Section), ReportError> {
    let name = ctx.plan.cloth;
    let dt = ctx.plan.frame_dt;
    let s = scene(name)?;
    let traces = all_methods(ctx, &s, dt, false)?;
    let chart = "failures-energy.svg";
    plot_lines(
        &ctx.file(chart),
        &LineChart {
            title: format!("{name} at dt = 1/60 s: total energy of every method"),
            x_desc: "time t (s)".into(),
            y_desc: "total energy E (J)".into(),
            lines: energy_lines(ctx, &traces, |t| &t.energies),
            x_range: Some((0.0, s.t_end)),
            y_range: Some(energy_window(&traces, |t| &t.energies)),
            size: (1100, 560),
        },
    )?;
    let rows = failure_rows(&traces);
    let stiff = stiff_spring(name)?;
    let round_off = RoundOff {
        energy_scale: s.energy_scale(),
    };
    let mut html = failures_html(ctx, &rows, chart, round_off);
    html.push_str(&stiff_spring_html(name, &stiff));
    html.push_str(&command(&format!(
        "timestep report{} (this section); timestep dt-limit --scene FILE.toml on a scene file with that spring's k",
        ctx.plan.flag()
    )));
    Ok((
        FailureSummary {
            scene: name,
            dt,
            chart,
            rows,
            stiff,
        },
        Section {
            id: "failures",
            title: "Where methods fail".into(),
            html,
        },
    ))
}

/// One row per method: where and why it diverged, and its largest energy.
fn failure_rows(traces: &[crate::runs::Trace]) -> Vec<FailureRow> {
    traces
        .iter()
        .map(|t| FailureRow {
            method: t.method,
            diverged_step: t.summary.diverged_step,
            reason: match (
                &t.summary.failure,
                t.summary.non_finite,
                t.summary.diverged_step,
            ) {
                (Some(_), _, _) => "step failed",
                (None, true, _) => "non-finite",
                (None, false, Some(_)) => "energy",
                _ => "-",
            },
            energy_max: t.summary.energy_max,
        })
        .collect()
}

/// The section's text, energy chart and table of failures.
fn failures_html(ctx: &Context, rows: &[FailureRow], chart: &str, round_off: RoundOff) -> String {
    let name = ctx.plan.cloth;
    let dt = ctx.plan.frame_dt;
    let failed: Vec<&str> = rows
        .iter()
        .filter(|r| r.diverged_step.is_some())
        .map(|r| r.method)
        .collect();
    let held: Vec<&str> = rows
        .iter()
        .filter(|r| r.diverged_step.is_none())
        .map(|r| r.method)
        .collect();
    let mut html = format!(
        "<p>{} Each on <code>{name}</code> at the animation step dt = 1/60 s = {} s, \
         compared with the measured limits of the stable-dt table. Diverged: {}. Held: {}. \
         Diverged means the energy rose above 10 energy scales, the state became non-finite, \
         or an implicit step failed for good.</p>\n",
        ctx.fixed_step_methods(),
        format_number(dt),
        if failed.is_empty() {
            "none".to_string()
        } else {
            failed.join(", ")
        },
        if held.is_empty() {
            "none".to_string()
        } else {
            held.join(", ")
        },
    );
    html.push_str(&figure(
        chart,
        &format!("{name}: total energy (J) against time (s) at dt = 1/60 s"),
    ));
    let f = TableFormat::of(rows.iter().map(|r| round_off.apply(r.energy_max)));
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            vec![
                escape(r.method),
                r.diverged_step.map_or("-".into(), |k| k.to_string()),
                r.reason.to_string(),
                f.text(round_off.apply(r.energy_max)),
                run_command(name, r.method, dt),
            ]
        })
        .collect();
    html.push_str(&captioned_table(
        &round_off.caption(),
        &[
            "method",
            "diverged at step",
            "why",
            "largest energy (J)",
            "command",
        ],
        &cells,
    ));
    html
}

/// The stiff-spring paragraph: how one spring 100x stiffer moves the fastest mode and the limit.
fn stiff_spring_html(name: &str, stiff: &StiffSpring) -> String {
    let join = |v: &[usize]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "<h3>A stiff spring sets the step</h3>\n<p>The stiff-spring scene of docs/stability.md: \
         <code>{name}</code> with spring {} (particles {} and {}) made 100x stiffer, k = {} N/m. \
         The mode analysis names it: <code>limiting_springs</code> = [{}], \
         <code>limiting_particles</code> = [{}]. The fastest mode goes from {} to {} rad/s and \
         symplectic Euler's predicted limit from {} s to {} s.</p>\n",
        stiff.spring,
        stiff.particles[0],
        stiff.particles[1],
        format_number(stiff.k),
        join(&stiff.limiting_springs),
        join(&stiff.limiting_particles),
        format_number(stiff.omega_max[0]),
        format_number(stiff.omega_max[1]),
        stiff.symplectic_euler_dt[0].text(),
        stiff.symplectic_euler_dt[1].text(),
    )
}
