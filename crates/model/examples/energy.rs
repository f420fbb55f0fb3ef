//! A hanging chain of three particles: forces, energy, momentum and a Jacobian check.
//!
//! `cargo run -p timestep-model --example energy`
use timestep_model::{
    check_force_jacobian, DampedPair, Gravity, Particles, Spring, SpringDamping, SpringForce,
    State, System,
};

fn main() -> Result<(), timestep_model::ModelError> {
    let mut system = System::new(Particles::new(vec![1.0, 0.3, 0.3, 0.3], &[0])?);
    let pairs = [(0, 1), (1, 2), (2, 3)];
    let springs = SpringForce::new(
        pairs
            .iter()
            .map(|&(i, j)| Spring::new(i, j, 400.0, 0.25))
            .collect(),
    );
    let dampers = SpringDamping::new(
        pairs
            .iter()
            .map(|&(i, j)| DampedPair::new(i, j, 0.5))
            .collect(),
    );
    let state = State::new(
        vec![
            0.0, 0.0, 0.0, 0.2, -0.1, 0.0, 0.4, -0.25, 0.05, 0.55, -0.45, 0.1,
        ],
        vec![0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.2, -0.1, 0.0, 0.3, -0.2, 0.1],
    )?;
    for (name, check) in [
        (
            "springs",
            check_force_jacobian(&springs, &system.snapshot(&state), 1e-6),
        ),
        (
            "spring damping",
            check_force_jacobian(&dampers, &system.snapshot(&state), 1e-6),
        ),
    ] {
        println!(
            "{name:<15} Jacobian vs finite differences: {:.2e}",
            check.max_error()
        );
    }
    system.add_force(springs)?;
    system.add_force(dampers)?;
    system.add_force(Gravity::standard())?;
    system.validate_state(&state)?;
    let mut f = vec![0.0; system.dof()];
    system.forces(&state, &mut f);
    println!(
        "force on the tip: ({:+.4}, {:+.4}, {:+.4}) N",
        f[9], f[10], f[11]
    );
    println!(
        "kinetic {:.5} J, potential {:.5} J, momentum {:?} kg m/s",
        system.kinetic_energy(&state),
        system.potential_energy(&state),
        system.momentum(&state)
    );
    Ok(())
}
