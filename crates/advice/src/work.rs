//! The most steps advice may take, counted before any run (`AdviceOptions::max_steps`).
use crate::accuracy::{accuracy_t_end, AccuracyCheck};
use crate::{AdviceError, AdviceOptions, Candidate};
use timestep_integrators::readable_number;
use timestep_precision::{run_step_bound, WorkBound};
use timestep_scenes::Scene;

/// Most steps [`advise`](crate::advise) may take on `scene` for the `screened` candidates
/// (those not decided by the spectrum alone), before any run: the reference (with a
/// tolerance), and per candidate, at its substeps and at each doubling a retry may try, one
/// confirmation run (at most `measure.max_steps` steps) and one accuracy run to the accuracy
/// end time. The step-cost samples are not counted: they stop on time
/// (`cost.budget_seconds` per candidate), not on a count.
pub fn advice_bound<'a>(
    scene: &Scene,
    screened: impl IntoIterator<Item = &'a Candidate>,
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
    for c in screened {
        let tries = (0..=options.retries)
            .map(|r| c.substeps.saturating_mul(1 << r.min(63)))
            .take_while(|&k| k == c.substeps || k <= options.max_substeps);
        let (mut confirmations, mut accuracy) = (0.0, 0.0);
        for substeps in tries {
            if options.confirm {
                confirmations += confirm_steps;
            }
            if options.tolerance.is_some() {
                let dt = options.frame / substeps as f64;
                accuracy += run_step_bound(scene.initial.t, t_end, dt);
            }
        }
        bound.add(
            format!("the confirmation runs of {}", c.method),
            confirmations,
        );
        bound.add(
            format!(
                "the accuracy runs of {} (from dt = {} s to t = {} s)",
                c.method,
                readable_number(c.dt),
                readable_number(t_end)
            ),
            accuracy,
        );
    }
    Ok(bound)
}
