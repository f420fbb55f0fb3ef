//! The frame-budget table on a small chain: the measures against the reference, and each
//! budget's verdict recomputed from the entries.
use timestep_integrators::{by_name, Xpbd};
use timestep_precision::{frame_budget, BudgetCandidate, BudgetEntry};
use timestep_scenes::builtin;

fn candidate(label: &str, name: &str, steps_per_frame: usize) -> BudgetCandidate {
    BudgetCandidate {
        label: label.into(),
        method: by_name(name).unwrap(),
        steps_per_frame,
    }
}

#[test]
fn the_table_measures_against_the_reference_and_names_the_lowest_error_within_each_budget() {
    let scene = builtin("chain-4").unwrap();
    let candidates = vec![
        candidate("se x20", "symplectic-euler", 20),
        candidate("se x40", "symplectic-euler", 40),
        BudgetCandidate {
            label: "xpbd x10".into(),
            method: Box::new(Xpbd::default()),
            steps_per_frame: 10,
        },
        candidate("be", "backward-euler", 1),
    ];
    let budgets = [1e-9, 0.05, 1e9];
    let table = frame_budget(&scene, &candidates, &budgets, &mut |_| {}).unwrap();
    assert_eq!(table.reference.error, Some(0.0));
    assert_eq!(table.entries.len(), 4);
    let by_label = |l: &str| table.entries.iter().find(|e| e.label == l).unwrap().clone();
    let (se20, se40, be) = (by_label("se x20"), by_label("se x40"), by_label("be"));
    // Symplectic Euler is first order: half the step, about half the error.
    let ratio = se40.error.unwrap() / se20.error.unwrap();
    assert!((0.35..0.7).contains(&ratio), "error ratio {ratio}");
    // A symplectic method keeps the kinetic energy; backward Euler damps it.
    let ke = |e: &BudgetEntry| e.kinetic_energy_ratio.unwrap();
    assert!((ke(&se40) - 1.0).abs() < 0.05, "{se40:?}");
    assert!(ke(&be) < ke(&se40), "{be:?}");
    for verdict in &table.budgets {
        let fits: Vec<&BudgetEntry> = table
            .entries
            .iter()
            .filter(|e| !e.diverged && e.ms_per_frame <= verdict.budget_ms)
            .collect();
        let lowest = fits
            .iter()
            .min_by(|a, b| a.error.unwrap().total_cmp(&b.error.unwrap()))
            .map(|e| e.label.clone());
        assert_eq!(verdict.winner, lowest, "budget {}", verdict.budget_ms);
        for best in &verdict.best {
            if let Some(e) = &best.entry {
                assert_eq!(e.method, best.method);
                assert!(e.ms_per_frame <= verdict.budget_ms);
            }
        }
    }
    assert_eq!(table.budgets[0].winner, None, "nothing fits 1e-9 ms");
    assert_eq!(table.budgets[2].winner.as_deref(), Some("se x40"));
}

#[test]
fn a_candidate_far_over_every_budget_stops_after_its_probe() {
    let scene = builtin("chain-4").unwrap();
    let candidates = vec![candidate("se x20", "symplectic-euler", 20)];
    // Every run costs more than STOP_FACTOR x 1e-9 ms a frame: the probe is all it gets.
    let tiny = frame_budget(&scene, &candidates, &[1e-9], &mut |_| {}).unwrap();
    let e = &tiny.entries[0];
    assert!(e.stopped_early, "{e:?}");
    assert_eq!((e.error, e.kinetic_energy_ratio), (None, None));
    assert!(e.ms_per_frame > 0.0 && e.wall_ms_per_frame > 0.0, "{e:?}");
    // Within reach of the budget, the candidate runs in full and is scored.
    let roomy = frame_budget(&scene, &candidates, &[1e9], &mut |_| {}).unwrap();
    let e = &roomy.entries[0];
    assert!(
        !e.stopped_early && e.error.is_some() && e.kinetic_energy_ratio.is_some(),
        "{e:?}"
    );
}
