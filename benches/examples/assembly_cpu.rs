//! The lower-triangle tangent assembly of linearized backward Euler (definite tangent, with
//! `K v` and the forces, as `linear-split/assembly-lower` of `benches/implicit_split.rs`) by
//! the one-pass pair path and block by block (the path before `JacobianSink::add_pair`),
//! interleaved in one process and timed by CPU time, for a loaded machine.
//!
//! `cargo run --release -p timestep-benches --example assembly_cpu -- cloth-64 400 3`
//! (arguments: scene, assemblies per round, rounds, optionally `pairs` or `block-by-block` alone).
use timestep_benches::{block_by_block, cpu_seconds, scene, warmed_stepper};
use timestep_integrators::{TangentAssembler, TangentMode};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("cloth-64", String::as_str);
    let reps: usize = args.get(1).map_or(Ok(400), |t| t.parse()).expect("reps");
    let rounds: usize = args.get(2).map_or(Ok(3), |t| t.parse()).expect("rounds");
    // Optional: only the variant with this label (for a profile).
    let only = args.get(3);
    let dt = 1.0 / 60.0;
    let sc: &'static _ = Box::leak(Box::new(scene(name)));
    let (_, state) = warmed_stepper(sc, "linearized-backward-euler", dt, 5);
    let blocks = block_by_block(&sc.system);
    for round in 0..rounds {
        for (label, system) in [("pairs", &sc.system), ("block-by-block", &blocks)] {
            if only.is_some_and(|o| o != label) {
                continue;
            }
            let asm = TangentAssembler::new(system, TangentMode::Definite).expect("assembler");
            let mut values = vec![0.0; asm.pattern().nnz()];
            let mut f = vec![0.0; system.dof()];
            let mut kv = vec![0.0; system.dof()];
            let cpu0 = cpu_seconds();
            for _ in 0..reps {
                system.forces_at(&state.x, &state.v, state.t, &mut f);
                kv.fill(0.0);
                asm.assemble_lower(
                    system,
                    &state.x,
                    &state.v,
                    state.t,
                    dt,
                    dt * dt,
                    &mut values,
                    Some((&state.v, &mut kv)),
                );
            }
            let cpu = (cpu_seconds() - cpu0) / reps as f64;
            let check: f64 = values.iter().sum::<f64>() + kv.iter().sum::<f64>();
            println!(
                "{name} round {round} {label}: {:.3} ms cpu per assembly, checksum {check:.12e}",
                1e3 * cpu
            );
        }
    }
}
