//! The cost model against measured runs. Timing tests: serialized here, in their own test
//! binary, so no other test of this crate runs beside them.
mod common;
use common::{measured_cost, stiff_spring_cloth};
use std::sync::Mutex;
use timestep_advice::{advise, AdviceOptions};
use timestep_scenes::{builtin, Scene};

static TIMING: Mutex<()> = Mutex::new(());

/// The advice's recommendation on `scene` against symplectic Euler with its substeps and one
/// linearized-backward-Euler step per frame, all run for 1 s (median of 3 runs): the
/// recommendation's (method, predicted, measured) cost per simulated second and the measured
/// cost of each of the two.
fn recommendation_against_the_two(scene: &Scene) -> ((String, f64, f64), Vec<(String, f64)>) {
    let advice = advise(scene, &AdviceOptions::default()).unwrap();
    let best = advice.recommendation().expect("a recommendation").clone();
    let frame = advice.frame;
    let measured_best = measured_cost(scene, best.method, best.substeps, frame, 3);
    let two = ["symplectic-euler", "linearized-backward-euler"]
        .iter()
        .map(|m| {
            let c = advice.candidates.iter().find(|c| c.method == *m).unwrap();
            (m.to_string(), measured_cost(scene, m, c.substeps, frame, 3))
        })
        .collect();
    (
        (
            best.method.to_string(),
            best.cost_per_simulated_second.unwrap(),
            measured_best,
        ),
        two,
    )
}

/// The recommendation costs no more than either of the two when run (within `noise`; itself
/// excluded, timed once), and its
/// predicted cost is within 2x of its measured one.
fn check_against_the_two(scene: &Scene, noise: f64) {
    let ((best, predicted, measured), two) = recommendation_against_the_two(scene);
    for (other, measured_other) in two.iter().filter(|(m, _)| *m != best) {
        assert!(
            measured <= noise * measured_other,
            "{best} {measured:.4e} s/s vs {other} {measured_other:.4e} s/s"
        );
    }
    let ratio = predicted / measured;
    assert!(
        (0.5..=2.0).contains(&ratio),
        "{best}: predicted {predicted:.4e} s/s, measured {measured:.4e} s/s"
    );
}

#[test]
fn on_cloth_16_the_recommendation_is_no_costlier_than_substepped_symplectic_euler_or_linearized_backward_euler(
) {
    // cloth-16 at 1/60 s: symplectic Euler x 40 and one linearized-backward-Euler step cost
    // about the same (docs/advice.md), velocity Verlet x 38 close by; 25% for timing noise.
    let _serial = TIMING.lock().unwrap_or_else(|e| e.into_inner());
    check_against_the_two(&builtin("cloth-16").unwrap(), 1.25);
}

#[test]
fn on_the_stiff_spring_cloth_the_recommendation_is_no_costlier_than_the_two() {
    // docs/stability.md's cloth-16 with spring 119-120 at 5e5 N/m: symplectic Euler needs 155
    // substeps, about 3x one linearized-backward-Euler step (docs/advice.md).
    let _serial = TIMING.lock().unwrap_or_else(|e| e.into_inner());
    check_against_the_two(&stiff_spring_cloth(5e5), 1.25);
}
