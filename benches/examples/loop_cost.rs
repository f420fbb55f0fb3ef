//! Run `STEPS` symplectic Euler steps on a scene (default cloth-64, dt = 7e-5 s) one of three
//! ways, for load-independent counts (`valgrind --tool=callgrind`, `perf stat -e task-clock`)
//! of the loops `benches/benches/baseline.rs` times:
//!
//! `cargo run --release -p timestep-benches --example loop_cost -- {plain|step|simulate|simulate-unfused|simulate-ledger|simulate-observed} STEPS [SCENE]`
//!
//! - `plain`: the hand-written loop (`plain_loop.rs`);
//! - `step`: `Stepper::step` in a loop;
//! - `simulate`: one `simulate` run of `STEPS` steps (divergence monitoring included);
//! - `simulate-unfused`: the same run through a stepper that only has `step`, so `simulate`
//!   takes the default `Stepper::step_into` (a rollback copy, then `step`) and its own
//!   kinetic-energy and finiteness passes: the loop before the fused update;
//! - `simulate-ledger`: `simulate` observed by an `EnergyLedger` as `timestep run` does; it
//!   prints the seconds of the run with the ledger's own time left out (`timestep run`'s
//!   `seconds`) and the ledger's time (the ledger computing everything itself, `observe`);
//! - `simulate-observed`: the same through `simulate_observed` and `observe_with`, the
//!   ledger taking each state's energy and damping power from the run, as `timestep run`
//!   does now.
//!
//! Set-up (scene, stepper, two warm-up steps) is the same for all three: subtract a run of
//! 0 steps to get the cost of the steps alone. Each way also prints the wall time of its
//! steps alone (`wall seconds`).
use timestep_benches::plain_loop::PlainLoop;
use timestep_benches::{scene, warmed_stepper};
use timestep_integrators::{
    simulate, simulate_observed, EnergyLedger, EvalStats, RunOptions, StepError, StepReport,
    Stepper,
};
use timestep_model::{State, System};

const DT: f64 = 7e-5;

/// A stepper reached through `step` only (the default `step_into`).
struct StepOnly(Box<dyn Stepper>);

impl Stepper for StepOnly {
    fn step(
        &mut self,
        system: &System,
        state: &mut State,
        dt: f64,
    ) -> Result<StepReport, StepError> {
        self.0.step(system, state, dt)
    }

    fn stats(&self) -> EvalStats {
        self.0.stats()
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage =
        "usage: loop_cost {plain|step|simulate|simulate-unfused|simulate-ledger|simulate-observed} STEPS [SCENE]";
    let (Some(way), Some(steps)) = (args.first(), args.get(1)) else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let Ok(steps) = steps.parse::<usize>() else {
        eprintln!("{usage}: STEPS must be a whole number, got {steps}");
        std::process::exit(2);
    };
    let sc = scene(args.get(2).map_or("cloth-64", String::as_str));
    let (mut stepper, mut state) = warmed_stepper(&sc, "symplectic-euler", DT, 2);
    let wall = std::time::Instant::now();
    match way.as_str() {
        "plain" => {
            let mut plain = PlainLoop::new(&sc).unwrap_or_else(|e| panic!("{e}"));
            for _ in 0..steps {
                plain.step(&mut state, DT);
            }
        }
        "step" => {
            for _ in 0..steps {
                stepper
                    .step(&sc.system, &mut state, DT)
                    .unwrap_or_else(|e| panic!("{e}"));
            }
        }
        "simulate" | "simulate-unfused" => {
            let options = RunOptions::new(DT, state.t + steps as f64 * DT, Some(sc.energy_scale()));
            let mut step_only = StepOnly(stepper);
            let stepper: &mut dyn Stepper = if way == "simulate" {
                step_only.0.as_mut()
            } else {
                &mut step_only
            };
            let summary = simulate(&sc.system, stepper, &mut state, &options, &mut |_, _| {})
                .unwrap_or_else(|e| panic!("{e}"));
            assert!(!summary.diverged() && summary.steps == steps, "{summary:?}");
        }
        "simulate-ledger" | "simulate-observed" => {
            let options = RunOptions::new(DT, state.t + steps as f64 * DT, Some(sc.energy_scale()));
            let mut ledger = EnergyLedger::for_order(&sc.system, 1);
            let mut ledger_seconds = 0.0;
            let start = std::time::Instant::now();
            let observed = way == "simulate-observed";
            let summary = simulate_observed(
                &sc.system,
                stepper.as_mut(),
                &mut state,
                &options,
                &mut |_, s, seen| {
                    let t0 = std::time::Instant::now();
                    if observed {
                        ledger.observe_with(&sc.system, s, seen.energy, seen.damping_power);
                    } else {
                        ledger.observe(&sc.system, s);
                    }
                    ledger_seconds += t0.elapsed().as_secs_f64();
                },
            )
            .unwrap_or_else(|e| panic!("{e}"));
            let seconds = start.elapsed().as_secs_f64() - ledger_seconds;
            assert!(!summary.diverged() && summary.steps == steps, "{summary:?}");
            println!("seconds without the ledger {seconds:.4}, ledger {ledger_seconds:.4}");
        }
        other => {
            eprintln!("{usage}: unknown way {other}");
            std::process::exit(2);
        }
    }
    // Wall time of the steps (set-up and warm-up excluded), comparable with `run`'s `seconds`.
    println!("wall seconds {:.4}", wall.elapsed().as_secs_f64());
    // Keep the result observable.
    println!(
        "{way} {steps} steps: x[0..3] of the last free particle = {:?}",
        state.position(sc.system.particle_count() - 1)
    );
}
