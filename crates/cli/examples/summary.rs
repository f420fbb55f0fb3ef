//! What `timestep run` does, from the library crates: load a scene, step it, print a summary.
//!
//! `cargo run -p timestep-cli --example summary -- chain-16 backward-euler 0.01`
use timestep_integrators::{by_name, simulate, RunOptions};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let scene = args.next().unwrap_or_else(|| "chain-16".into());
    let method = args.next().unwrap_or_else(|| "backward-euler".into());
    let dt: f64 = args.next().map_or(Ok(0.01), |s| s.parse())?;
    let scene = timestep_scenes::load(&scene)?;
    let mut stepper = by_name(&method)?.init(&scene.system)?;
    let mut state = scene.initial.clone();
    let options = RunOptions {
        dt,
        t_end: scene.t_end,
        energy_scale: Some(scene.energy_scale()),
        max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
    };
    let summary = simulate(
        &scene.system,
        stepper.as_mut(),
        &mut state,
        &options,
        &mut |_, _| {},
    )?;
    println!(
        "{} with {method} at dt = {dt} s: {} steps, energy {:.4} -> {:.4} J, diverged: {}",
        scene.name,
        summary.steps,
        summary.energy_initial,
        summary.energy_final,
        summary.diverged()
    );
    Ok(())
}
