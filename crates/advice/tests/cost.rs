//! The cost model against measured runs. Timing tests: serialized here, in their own test
//! binary, so no other test of this crate runs beside them.
mod common;
use common::{measured_costs, stiff_spring_cloth};
use std::sync::Mutex;
use timestep_advice::{advise, AdviceOptions};
use timestep_scenes::{builtin, Scene};

static TIMING: Mutex<()> = Mutex::new(());

/// The advice's recommendation on `scene` against symplectic Euler with its substeps and one
/// linearized-backward-Euler step per frame, all run for 1 s (interleaved, fastest of 3):
/// the recommendation's (method, predicted, measured) cost per simulated second and the
/// measured cost of each of the two others.
fn recommendation_against_the_two(scene: &Scene) -> ((String, f64, f64), Vec<(String, f64)>) {
    let advice = advise(scene, &AdviceOptions::default()).unwrap();
    let best = advice.recommendation().expect("a recommendation").clone();
    let mut runs = vec![(best.method, best.substeps)];
    for m in ["symplectic-euler", "linearized-backward-euler"] {
        if m != best.method {
            let c = advice.candidates.iter().find(|c| c.method == m).unwrap();
            runs.push((c.method, c.substeps));
        }
    }
    let measured = measured_costs(scene, &runs, advice.frame, 3);
    (
        (
            best.method.to_string(),
            best.cost_per_simulated_second.unwrap(),
            measured[0],
        ),
        runs[1..]
            .iter()
            .zip(&measured[1..])
            .map(|(&(m, _), &t)| (m.to_string(), t))
            .collect(),
    )
}

/// The recommendation costs no more than either of the two when run (within `noise`), and its
/// predicted cost is within 2x of its measured one.
fn check_against_the_two(scene: &Scene, noise: f64) {
    let ((best, predicted, measured), others) = recommendation_against_the_two(scene);
    for (other, measured_other) in &others {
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
    // about the same (docs/advice.md), velocity Verlet x 38 close by. A near-tie: the advice's
    // sampled costs and these runs are minutes apart on a machine whose speed swings by up to
    // 1.5x, so 50% for timing noise (a wrong pick, e.g. an implicit Newton method at 4-6x,
    // still fails).
    let _serial = TIMING.lock().unwrap_or_else(|e| e.into_inner());
    check_against_the_two(&builtin("cloth-16").unwrap(), 1.5);
}

#[test]
fn on_the_stiff_spring_cloth_the_recommendation_is_no_costlier_than_the_two() {
    // docs/stability.md's cloth-16 with spring 119-120 at 5e5 N/m: symplectic Euler needs 155
    // substeps, about 3x one linearized-backward-Euler step (docs/advice.md).
    let _serial = TIMING.lock().unwrap_or_else(|e| e.into_inner());
    check_against_the_two(&stiff_spring_cloth(5e5), 1.25);
}
