//! The frame-budget table on a small chain: the measures against the reference, and each
//! budget's verdict recomputed from the entries.
use timestep_integrators::{by_name, Xpbd};
use timestep_precision::{frame_budget, BudgetCandidate, BudgetEntry};
use timestep_scenes::{builtin, Scene};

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
    check_measures_by_hand(&scene, &table.reference, "rk4", 512, None);
    for (label, name) in [("se x20", "symplectic-euler"), ("be", "backward-euler")] {
        let e = table.entries.iter().find(|e| e.label == label).unwrap();
        check_measures_by_hand(&scene, e, name, e.steps_per_frame, Some(&table.reference));
    }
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

/// What the table's measures are by docs/benchmarks.md ("Frame budget"), computed by an own
/// loop of `name` at `steps_per_frame` steps per 1/60 s frame for 2 s: the largest particle
/// distance to the reference at 0.5 s (frame 30), the largest spring strain over the 120 frames,
/// and the kinetic energy averaged over the frames of the second second (61-120).
fn by_hand(scene: &Scene, name: &str, steps_per_frame: usize) -> (Vec<f64>, f64, f64) {
    let method = by_name(name).unwrap();
    let mut stepper = method.init(&scene.system).unwrap();
    let mut s = scene.initial.clone();
    let dt = 1.0 / (60.0 * steps_per_frame as f64);
    let (mut at_half_second, mut strain, mut kinetic) = (Vec::new(), 0.0f64, 0.0);
    for frame in 1..=120 {
        for _ in 0..steps_per_frame {
            stepper.step(&scene.system, &mut s, dt).unwrap();
        }
        if frame == 30 {
            at_half_second = s.x.clone();
        }
        for sp in &scene.springs {
            let d = (0..3)
                .map(|c| (s.x[3 * sp.i + c] - s.x[3 * sp.j + c]).powi(2))
                .sum::<f64>()
                .sqrt();
            strain = strain.max((d - sp.rest_length).abs() / sp.rest_length);
        }
        if frame > 60 {
            kinetic += scene.system.kinetic_energy(&s) / 60.0;
        }
    }
    (at_half_second, strain, kinetic)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1e-300)
}

/// `entry`'s error, strain and kinetic-energy ratio against [`by_hand`]'s (the error and the
/// ratio against the reference's own loop; the reference itself has only strain and energy).
fn check_measures_by_hand(
    scene: &Scene,
    entry: &BudgetEntry,
    name: &str,
    steps_per_frame: usize,
    reference: Option<&BudgetEntry>,
) {
    let (x, strain, kinetic) = by_hand(scene, name, steps_per_frame);
    assert!(
        close(entry.max_strain, strain),
        "{entry:?}: strain {strain}"
    );
    let Some(reference) = reference else {
        return;
    };
    let (x_ref, _, kinetic_ref) = by_hand(scene, "rk4", 512);
    let error = (0..x.len() / 3)
        .map(|p| {
            (0..3)
                .map(|c| (x[3 * p + c] - x_ref[3 * p + c]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(0.0, f64::max);
    assert!(
        close(entry.error.unwrap(), error),
        "{entry:?}: error {error}"
    );
    let ratio = kinetic / kinetic_ref;
    assert!(
        close(entry.kinetic_energy_ratio.unwrap(), ratio),
        "{entry:?}: kinetic energy ratio {ratio}"
    );
    assert_eq!(reference.steps_per_frame, 512, "RK4 at 1/30720 s");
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

#[test]
fn the_standard_candidates_add_both_orders_x240_on_cloth_64_and_tethers_only_with_pins() {
    use timestep_precision::{candidates_for, scene_candidates, TETHER_SLACKS, TETHER_SUBSTEPS};
    let labels = |list: &[BudgetCandidate]| -> Vec<String> {
        list.iter().map(|c| c.label.clone()).collect()
    };
    let small = candidates_for(1024, 2);
    let big = scene_candidates(&builtin("cloth-64").unwrap());
    let unpinned = candidates_for(1024, 0);
    for order in ["scene", "coloured"] {
        for n in [1, 2, 5, 10, 20, 40, 80, 160] {
            let label = format!("xpbd x{n} {order}");
            let c = small.iter().find(|c| c.label == label).expect(&label);
            assert_eq!(c.steps_per_frame, n);
            assert_eq!(c.method.constraint_order().unwrap().as_str(), order);
        }
        let x240 = format!("xpbd x240 {order}");
        assert!(labels(&big).contains(&x240) && !labels(&small).contains(&x240));
    }
    let tethered: Vec<&BudgetCandidate> = small
        .iter()
        .filter(|c| c.method.tethers().is_some())
        .collect();
    assert_eq!(tethered.len(), TETHER_SLACKS.len() * TETHER_SUBSTEPS.len());
    for c in &tethered {
        let slack = c.method.tethers().unwrap();
        assert_eq!(
            c.label,
            format!("xpbd x{} tethers {slack}", c.steps_per_frame)
        );
    }
    assert!(unpinned.iter().all(|c| c.method.tethers().is_none()));
    assert_eq!(unpinned.len() + tethered.len(), small.len());
    assert_eq!(big.len(), small.len() + 2);
}

#[test]
fn the_report_runs_each_of_its_listed_candidates_once_from_the_standard_list() {
    use timestep_precision::{report_candidates, standard_candidates, REPORT_CANDIDATES};
    let report = report_candidates();
    let standard = standard_candidates();
    let labels: Vec<&str> = report.iter().map(|c| c.label.as_str()).collect();
    assert_eq!(
        labels,
        REPORT_CANDIDATES.to_vec(),
        "a listed label is not a standard candidate"
    );
    for c in &report {
        let s = standard.iter().find(|s| s.label == c.label).unwrap();
        assert_eq!(c.steps_per_frame, s.steps_per_frame, "{}", c.label);
        assert_eq!(c.method.tethers(), s.method.tethers(), "{}", c.label);
        assert_eq!(
            c.method.constraint_order(),
            s.method.constraint_order(),
            "{}",
            c.label
        );
    }
}

/// Symplectic Euler that counts the steps it takes outside a rayon pool, where the spring
/// kernels cannot split their work.
#[cfg(feature = "parallel")]
mod watched {
    use std::sync::atomic::{AtomicUsize, Ordering};
    use timestep_integrators::{by_name, EvalStats, Integrator, IntegratorError, MethodInfo};
    use timestep_integrators::{StepError, StepReport, Stepper};
    use timestep_model::{State, System};

    pub static OUTSIDE: AtomicUsize = AtomicUsize::new(0);
    pub static INSIDE: AtomicUsize = AtomicUsize::new(0);

    pub struct Watched;

    impl Integrator for Watched {
        fn info(&self) -> MethodInfo {
            by_name("symplectic-euler").unwrap().info()
        }
        fn init(&self, system: &System) -> Result<Box<dyn Stepper>, IntegratorError> {
            Ok(Box::new(WatchedStepper(
                by_name("symplectic-euler").unwrap().init(system)?,
            )))
        }
    }

    struct WatchedStepper(Box<dyn Stepper>);

    impl Stepper for WatchedStepper {
        fn step(&mut self, s: &System, y: &mut State, h: f64) -> Result<StepReport, StepError> {
            let count = match rayon::current_thread_index() {
                Some(_) => &INSIDE,
                None => &OUTSIDE,
            };
            count.fetch_add(1, Ordering::Relaxed);
            self.0.step(s, y, h)
        }
        fn stats(&self) -> EvalStats {
            self.0.stats()
        }
    }
}

/// Called from outside any rayon pool, the table still steps every run inside one (of
/// rayon's default size, which its `threads` reports), as `timestep run` does: the kernels
/// split their work only there.
#[cfg(feature = "parallel")]
#[test]
fn the_runs_step_inside_a_rayon_pool() {
    use std::sync::atomic::Ordering;
    assert!(rayon::current_thread_index().is_none());
    let scene = builtin("chain-4").unwrap();
    let candidates = vec![BudgetCandidate {
        label: "watched se x20".into(),
        method: Box::new(watched::Watched),
        steps_per_frame: 20,
    }];
    let table = frame_budget(&scene, &candidates, &[1e9], &mut |_| {}).unwrap();
    assert_eq!(watched::OUTSIDE.load(Ordering::Relaxed), 0);
    assert!(watched::INSIDE.load(Ordering::Relaxed) >= 20 * 120);
    assert_eq!(table.entries[0].threads, rayon::current_num_threads());
}
