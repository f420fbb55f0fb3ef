//! The cost model against measured runs. Timing tests: serialized here, in their own test
//! binary, so no other test of this crate runs beside them.
mod common;
use common::{measured_cost, stiff_spring_cloth};
use std::sync::Mutex;
use timestep_advice::{advise, AdviceOptions};
use timestep_scenes::{builtin, Scene};

static TIMING: Mutex<()> = Mutex::new(());

/// The advice on `scene` and the measured cost (s per simulated second, median of 3 runs of
/// 1 s) of its symplectic-Euler and linearized-backward-Euler candidates, as (winner, other).
fn winner_against_the_other(scene: &Scene) -> ((String, f64, f64), (String, f64)) {
    let advice = advise(scene, &AdviceOptions::default()).unwrap();
    let best = advice.recommendation().expect("a recommendation").clone();
    let pair = ["symplectic-euler", "linearized-backward-euler"];
    assert!(
        pair.contains(&best.method),
        "recommended {} ({:#?})",
        best.method,
        advice.candidates
    );
    let other = advice
        .candidates
        .iter()
        .find(|c| pair.contains(&c.method) && c.method != best.method)
        .unwrap();
    let frame = advice.frame;
    let measured_best = measured_cost(scene, best.method, best.substeps, frame, 3);
    let measured_other = measured_cost(scene, other.method, other.substeps, frame, 3);
    (
        (
            best.method.to_string(),
            best.cost_per_simulated_second.unwrap(),
            measured_best,
        ),
        (other.method.to_string(), measured_other),
    )
}

#[test]
fn on_cloth_16_the_cheaper_of_substepped_symplectic_euler_and_linearized_backward_euler_wins_as_predicted(
) {
    let _serial = TIMING.lock().unwrap_or_else(|e| e.into_inner());
    let scene = builtin("cloth-16").unwrap();
    let ((best, predicted, measured), (other, measured_other)) = winner_against_the_other(&scene);
    // The winner is the cheaper one when both are actually run (25% for timing noise) ...
    assert!(
        measured <= 1.25 * measured_other,
        "{best} {measured:.4e} s/s vs {other} {measured_other:.4e} s/s"
    );
    // ... and its predicted cost per simulated second is within 2x of the measured one.
    let ratio = predicted / measured;
    assert!(
        (0.5..=2.0).contains(&ratio),
        "{best}: predicted {predicted:.4e} s/s, measured {measured:.4e} s/s"
    );
}

#[test]
fn on_the_stiff_spring_cloth_the_near_tie_goes_to_the_measured_cheaper() {
    // docs/stability.md's cloth-16 with spring 119-120 at 5e5 N/m: symplectic Euler needs about
    // 155 substeps, and then costs about as much per frame as one linearized-backward-Euler
    // step (docs/advice.md). The advice must pick the one a measured run finds cheaper, within
    // the noise of timing on a shared machine (50%).
    let _serial = TIMING.lock().unwrap_or_else(|e| e.into_inner());
    let scene = stiff_spring_cloth(5e5);
    let ((best, predicted, measured), (other, measured_other)) = winner_against_the_other(&scene);
    assert!(
        measured <= 1.5 * measured_other,
        "{best} {measured:.4e} s/s vs {other} {measured_other:.4e} s/s"
    );
    let ratio = predicted / measured;
    assert!(
        (0.5..=2.0).contains(&ratio),
        "{best}: predicted {predicted:.4e} s/s, measured {measured:.4e} s/s"
    );
}
