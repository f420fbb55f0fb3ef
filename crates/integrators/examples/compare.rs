//! Every method on the unit oscillator (x = cos t) at dt = 0.1 s for 10 s: error and energy.
//!
//! `cargo run -p timestep-integrators --example compare`
use timestep_integrators::{registry, simulate, RunOptions};
use timestep_model::{Particles, Spring, SpringForce, State, System};

fn main() {
    let mut system = System::new(Particles::new(vec![1.0, 1.0], &[0]).expect("masses"));
    system
        .add_force(SpringForce::new(vec![Spring::new(0, 1, 1.0, 0.0)]))
        .expect("spring");
    println!(
        "{:<26} {:>12} {:>12} {:>8}",
        "method", "|x - cos t|", "energy (J)", "diverged"
    );
    for method in registry() {
        let mut state = State::at_rest(vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0]).expect("state");
        let mut stepper = method.init(&system).expect("set-up");
        let options = RunOptions {
            dt: 0.1,
            t_end: 10.0,
            energy_scale: Some(0.5),
            max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
        };
        let summary = simulate(
            &system,
            stepper.as_mut(),
            &mut state,
            &options,
            &mut |_, _| {},
        )
        .expect("run");
        let error = (state.x[3] - 10f64.cos()).abs();
        println!(
            "{:<26} {:>12.3e} {:>12.6} {:>8}",
            method.info().name,
            error,
            summary.energy_final,
            summary.diverged()
        );
    }
}
