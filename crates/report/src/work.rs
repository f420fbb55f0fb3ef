//! The most steps a report may take, counted before any run (`ReportOptions::max_steps`).
use crate::sections::{replay::REPLAY_METHODS, scene, work_precision};
use crate::{Plan, ReportError};
use std::path::Path;
use timestep_integrators::{by_name, Integrator};
use timestep_precision::{
    frame_budget_bound, halvings, lowest_start_dt, report_candidates, run_step_bound, sweep_bound,
    SweepOptions, WorkBound,
};
use timestep_scenes::Scene;
use timestep_stability::{analyse, predicted_dt, searches_step_bound, smallest_limit};

/// Steps of `methods` each run once on `scene` at `dt` to its `t_end`.
fn runs(scene: &Scene, methods: usize, dt: f64) -> f64 {
    methods as f64 * run_step_bound(scene.initial.t, scene.t_end, dt)
}

/// Most steps [`build_report`](crate::build_report) may take with `plan` and `methods`,
/// section by section, before any run: the stable-dt searches (their bound), the timed step
/// costs, the work-precision sweeps (each from the smallest limit its method's search can
/// report; the pairs' tolerance runs aside, as in `sweep_bound`), the frame budget, and the
/// fixed-dt runs of the energy, failures, ledger (at the smallest limit of symplectic Euler,
/// or 1e-3 s) and replay sections.
pub fn report_bound(
    plan: &Plan,
    methods: &[Box<dyn Integrator>],
    out: &Path,
) -> Result<WorkBound, ReportError> {
    let mut bound = WorkBound::default();
    let n = methods.len();
    for name in plan.stable_scenes() {
        let s = scene(name)?;
        let steps = searches_step_bound(&s, &analyse(&s)?, methods, &plan.measure)?;
        bound.add(format!("stable dt of {name}"), steps);
    }
    bound.add(
        format!("step costs on {}", plan.cost_scene),
        (n * plan.cost_steps) as f64,
    );
    let base = work_precision::sweep_options(plan, out);
    for name in work_precision::scenes(plan) {
        let s = scene(name)?;
        let analysis = analyse(&s)?;
        for m in methods {
            let start = lowest_start_dt(&s, &analysis, m.as_ref(), &base)?;
            let opts = SweepOptions {
                dts: Some(halvings(start, &base)),
                ..base.clone()
            };
            let part = sweep_bound(&s, std::slice::from_ref(m), &opts)?;
            bound.extend(&format!("work-precision of {name}"), part);
        }
    }
    bound.extend(
        &format!("frame budget of {}", plan.budget_cloth),
        frame_budget_bound(&scene(plan.budget_cloth)?, &report_candidates()),
    );
    let cloth = scene(plan.cloth)?;
    for (name, dt) in [
        ("oscillator", plan.oscillator_dt),
        ("pendulum", plan.pendulum_dt),
    ] {
        bound.add(format!("energy on {name}"), runs(&scene(name)?, n, dt));
    }
    bound.add(
        format!("failures on {}", plan.cloth),
        runs(&cloth, n, plan.frame_dt),
    );
    let se = by_name("symplectic-euler")?;
    for name in [plan.chain, plan.cloth] {
        let s = scene(name)?;
        let a = analyse(&s)?;
        let predicted = predicted_dt(se.as_ref(), a.omega_max, a.zeta)?;
        // The ledger's dt, 4 digits of `ledger_fraction` x the measured limit (or 1e-3 s).
        let limit = smallest_limit(&s, predicted, a.omega_max, &plan.measure).min(1e-3);
        let dt = plan.ledger_fraction * limit * (1.0 - 1e-3);
        bound.add(format!("energy ledger on {name}"), runs(&s, n, dt));
        bound.add(
            format!("replay on {name}"),
            runs(&s, REPLAY_METHODS.len(), plan.frame_dt),
        );
    }
    Ok(bound)
}
