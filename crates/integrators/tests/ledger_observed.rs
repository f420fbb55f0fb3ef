//! The energy ledger fed by `simulate_observed` (`observe_with`: the run's energy and the
//! stepper's damping power) against the ledger that computes everything itself (`observe`):
//! same run bit for bit, same energies bit for bit, totals equal to round-off.
use timestep_integrators::{
    by_name, simulate, simulate_observed, EnergyLedger, LedgerStep, RunOptions, RunSummary,
};
use timestep_scenes::{builtin, Scene};

/// Everything one run records: the summary, each ledger step, the ledger's totals, and for
/// the observed run the steps whose damping power came from the stepper.
struct Record {
    summary: RunSummary,
    steps: Vec<LedgerStep>,
    physical_loss: f64,
    numerical_change: f64,
    powers_given: usize,
}

fn run(scene: &Scene, method: &str, dt: f64, t_end: f64, observed: bool) -> Record {
    let integrator = by_name(method).unwrap();
    let system = &scene.system;
    let mut stepper = integrator.init(system).unwrap();
    let mut state = scene.initial.clone();
    let mut ledger = EnergyLedger::for_order(system, integrator.order());
    let mut probe = EnergyLedger::for_order(system, integrator.order());
    let mut steps = Vec::new();
    let mut powers_given = 0;
    let options = RunOptions::new(dt, t_end, Some(scene.energy_scale()));
    let summary = if observed {
        simulate_observed(
            system,
            stepper.as_mut(),
            &mut state,
            &options,
            &mut |_, s, seen| {
                assert_eq!(
                    seen.energy.to_bits(),
                    system.total_energy(s).to_bits(),
                    "{method}: the observed energy is not total_energy's"
                );
                if let Some(p) = seen.damping_power {
                    let own = probe.damping_power(system, s);
                    assert!(
                        (p - own).abs() <= 1e-12 * own.abs().max(1e-300),
                        "{method} at t = {}: stepper's power {p} against {own}",
                        s.t
                    );
                    powers_given += 1;
                }
                steps.extend(ledger.observe_with(system, s, seen.energy, seen.damping_power));
            },
        )
    } else {
        simulate(
            system,
            stepper.as_mut(),
            &mut state,
            &options,
            &mut |_, s| {
                steps.extend(ledger.observe(system, s));
            },
        )
    }
    .unwrap();
    assert!(!summary.diverged(), "{method} diverged on {}", scene.name);
    Record {
        summary,
        steps,
        physical_loss: ledger.physical_loss(),
        numerical_change: ledger.numerical_change(),
        powers_given,
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
}

fn compare(scene_name: &str, method: &str, dt: f64, t_end: f64) -> Record {
    let scene = builtin(scene_name).unwrap();
    let own = run(&scene, method, dt, t_end, false);
    let fed = run(&scene, method, dt, t_end, true);
    let what = format!("{method} on {scene_name}");
    assert_eq!(own.summary, fed.summary, "{what}: summaries differ");
    assert_eq!(own.steps.len(), fed.steps.len(), "{what}");
    for (a, b) in own.steps.iter().zip(&fed.steps) {
        assert_eq!(
            a.energy.to_bits(),
            b.energy.to_bits(),
            "{what} at t = {}",
            a.t
        );
        assert_eq!(
            a.energy_change.to_bits(),
            b.energy_change.to_bits(),
            "{what} at t = {}",
            a.t
        );
        assert_eq!(a.dt.to_bits(), b.dt.to_bits(), "{what}");
    }
    assert!(
        own.physical_loss > 0.0,
        "{what}: no damping work to compare"
    );
    assert!(
        close(own.physical_loss, fed.physical_loss),
        "{what}: physical loss {} against {}",
        own.physical_loss,
        fed.physical_loss
    );
    assert!(
        close(own.numerical_change, fed.numerical_change),
        "{what}: numerical change {} against {}",
        own.numerical_change,
        fed.numerical_change
    );
    fed
}

#[test]
fn symplectic_euler_takes_the_power_from_its_force_pass() {
    for (scene, dt, t_end) in [("chain-16", 1e-3, 0.5), ("cloth-16", 1e-4, 0.05)] {
        let fed = compare(scene, "symplectic-euler", dt, t_end);
        // Every state but the first and the last is closed by a next step that reported it.
        assert_eq!(
            fed.powers_given,
            fed.summary.steps - 1,
            "symplectic-euler on {scene}: the ledger fell back to its own damper pass"
        );
    }
}

#[test]
fn rk4_and_backward_euler_ledgers_agree_with_the_ledgers_own_passes() {
    for (scene, dt, t_end) in [("chain-16", 1e-3, 0.5), ("cloth-16", 1e-4, 0.05)] {
        for method in ["rk4", "backward-euler"] {
            compare(scene, method, dt, t_end);
        }
    }
}

#[test]
fn drag_power_comes_from_the_force_pass() {
    // Drag (`damped-oscillator`): P = -c |v|^2 summed in `Drag`'s force loop.
    let fed = compare("damped-oscillator", "symplectic-euler", 0.01, 10.0);
    assert_eq!(fed.powers_given, fed.summary.steps - 1);
}
