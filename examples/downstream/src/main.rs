//! A small system built in code with a user-defined force, stepped with an explicit, a
//! symplectic and an implicit method from `timestep-integrators`.
use downstream_wind::Wind;
use timestep_integrators::by_name;
use timestep_model::{
    check_force_jacobian, Gravity, Particles, Spring, SpringForce, State, System,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let wind = Wind {
        push: 0.2,
        speed: 3.0,
        drag: 0.05,
        turn_rate: 0.5,
    };

    // Verify the wind's Jacobian blocks against central differences in one call.
    let (x, v, mass) = (
        [0.0, 1.0, 0.0, 0.3, 0.8, 0.1],
        [0.2, -0.1, 0.4, 1.0, 0.0, -0.3],
        [0.5, 0.5],
    );
    let check = check_force_jacobian(
        &wind,
        &timestep_model::Snapshot {
            x: &x,
            v: &v,
            t: 1.3,
            mass: &mass,
        },
        1e-6,
    );
    println!(
        "wind Jacobian: largest relative error {:.3e}",
        check.max_error()
    );

    // Three particles hanging in a chain from a pinned anchor, in the wind.
    let mut system = System::new(Particles::new(vec![1.0, 0.2, 0.2], &[0])?);
    system.add_force(SpringForce::new(vec![
        Spring::new(0, 1, 200.0, 0.5),
        Spring::new(1, 2, 200.0, 0.5),
    ]))?;
    system.add_force(Gravity::standard())?;
    system.add_force(wind)?;
    let start = State::at_rest(vec![0.0, 0.0, 0.0, 0.0, -0.5, 0.0, 0.0, -1.0, 0.0])?;
    system.validate_state(&start)?;

    for method in ["rk4", "velocity-verlet", "backward-euler"] {
        let mut stepper = by_name(method)?.init(&system)?;
        let mut state = start.clone();
        for _ in 0..500 {
            stepper.step(&system, &mut state, 0.004)?;
        }
        println!(
            "{method:<16} t = {:.1} s  energy {:+.6} J  tip at ({:+.4}, {:+.4}, {:+.4}) m",
            state.t,
            system.total_energy(&state),
            state.x[6],
            state.x[7],
            state.x[8]
        );
    }
    Ok(())
}
