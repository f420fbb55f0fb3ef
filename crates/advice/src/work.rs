//! The most steps advice may take, counted before any run (`AdviceOptions::max_steps`).
use crate::accuracy::{accuracy_t_end, AccuracyCheck};
use crate::candidate::substeps_for;
use crate::{AdviceError, AdviceOptions};
use timestep_integrators::{readable_number, Integrator};
use timestep_precision::{run_step_bound, WorkBound};
use timestep_scenes::Scene;
use timestep_stability::{predicted_dt, search_run_bound, search_step_bound, ModeAnalysis};

/// Most steps [`advise`](crate::advise) may take on `scene` for `methods`, before any run:
/// the reference (with a tolerance), and per method that the spectrum does not decide (a
/// limit the frame's `max_substeps` cannot meet is never run) its stable-dt search (with
/// `confirm`: any candidate's limit may be measured), and at each substep count a retry may try, one
/// confirmation run (at most `measure.max_steps` steps), one accuracy run (with a tolerance)
/// and one energy-ledger run to the accuracy end time. A measured limit can set any substep
/// count up to `max_substeps` (more decides the candidate without a run), so with `confirm`
/// the runs are counted at `max_substeps`; without it, at the predicted substeps. The
/// step-cost samples are not counted: they stop on time (`cost.budget_seconds` per
/// candidate), not on a count.
pub fn advice_bound(
    scene: &Scene,
    methods: &[Box<dyn Integrator>],
    analysis: &ModeAnalysis,
    options: &AdviceOptions,
) -> Result<WorkBound, AdviceError> {
    let mut bound = WorkBound::default();
    let t_end = accuracy_t_end(scene, options.frame, options.accuracy_t_end);
    if let Some(tolerance) = options.tolerance {
        let reference = AccuracyCheck::reference_options(tolerance);
        bound.add(
            format!("the rk4 reference to t = {} s", readable_number(t_end)),
            reference.step_bound(scene, t_end)?,
        );
    }
    let m = &options.measure;
    let confirm_steps = m.max_steps.max(4 * m.windows.max(2)) as f64;
    for method in methods {
        let name = method.info().name;
        let predicted = predicted_dt(method.as_ref(), analysis.omega_max, analysis.zeta)?;
        let by_prediction = substeps_for(options.frame, predicted, options.safety)
            .filter(|&k| k <= options.max_substeps as f64);
        let Some(predicted_substeps) = by_prediction else {
            continue; // decided by the spectrum: never run, never measured
        };
        let first = if options.confirm {
            // Each search run stops at `measure.max_steps` steps.
            let runs = search_run_bound(scene, predicted, analysis.omega_max, m);
            bound.add(
                format!("the stable-dt search of {name}"),
                search_step_bound(scene, predicted, analysis.omega_max, m)
                    .min(runs * m.max_steps as f64),
            );
            options.max_substeps
        } else {
            predicted_substeps as usize
        };
        let tries = (0..=options.retries)
            .map(|r| first.saturating_mul(1 << r.min(63)))
            .take_while(|&k| k == first || k <= options.max_substeps);
        let (mut confirmations, mut runs) = (0.0, 0.0);
        for substeps in tries {
            if options.confirm {
                confirmations += confirm_steps;
            }
            let dt = options.frame / substeps as f64;
            let per_run = run_step_bound(scene.initial.t, t_end, dt);
            runs += per_run
                * if options.tolerance.is_some() {
                    2.0
                } else {
                    1.0
                };
        }
        bound.add(format!("the confirmation runs of {name}"), confirmations);
        bound.add(
            format!(
                "the accuracy and energy runs of {name} (from dt = {} s to t = {} s)",
                readable_number(options.frame / first as f64),
                readable_number(t_end)
            ),
            runs,
        );
    }
    Ok(bound)
}
