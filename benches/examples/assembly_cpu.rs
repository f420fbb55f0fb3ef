//! The lower-triangle tangent assembly of linearized backward Euler (definite tangent, with
//! `K v` and the forces, as `linear-split/assembly-lower` of `benches/implicit_split.rs`) by
//! the one-pass pair path and block by block (the path before `JacobianSink::add_pair`), and
//! the full matrix by the pair path (`pairs-full`), interleaved in one process and timed by
//! CPU time, for a loaded machine. `pairs-two-at-once` runs the pair path on two threads at
//! once, each into its own buffers: the wall time per assembly against `pairs` alone bounds
//! what splitting one assembly over two cores could gain, and `reduction` times the sum of two
//! value arrays that such a split needs for a fixed summation order (docs/benchmarks.md).
//!
//! `cargo run --release -p timestep-benches --example assembly_cpu -- cloth-64 400 3`
//! (arguments: scene, assemblies per round, rounds, optionally `pairs`, `block-by-block`,
//! `pairs-full`, `pairs-two-at-once` or `reduction` alone).
use std::time::Instant;
use timestep_benches::{block_by_block, cpu_seconds, scene, warmed_stepper};
use timestep_integrators::{TangentAssembler, TangentMode};
use timestep_model::{State, System};

const DT: f64 = 1.0 / 60.0;

/// One assembler with its buffers: set up outside the timed loop.
struct Assembly {
    asm: TangentAssembler,
    values: Vec<f64>,
    f: Vec<f64>,
    kv: Vec<f64>,
}

impl Assembly {
    fn new(system: &System) -> Self {
        let asm = TangentAssembler::new(system, TangentMode::Definite).expect("assembler");
        let values = vec![0.0; asm.pattern().nnz()];
        let (f, kv) = (vec![0.0; system.dof()], vec![0.0; system.dof()]);
        Self { asm, values, f, kv }
    }

    /// `reps` assemblies (with the forces and `K v`) at `state`, the lower triangle or the
    /// full matrix; returns a checksum of the last one.
    fn run(&mut self, system: &System, state: &State, reps: usize, lower: bool) -> f64 {
        // Lower triangle (linearized backward Euler, and the Newton methods with a symmetric
        // tangent) or the full matrix (`pairs-full`, the unsymmetric kind).
        let assemble = if lower {
            TangentAssembler::assemble_lower
        } else {
            TangentAssembler::assemble
        };
        let (x, v) = (&state.x, &state.v);
        for _ in 0..reps {
            system.forces_at(x, v, state.t, &mut self.f);
            self.kv.fill(0.0);
            let kv = Some((&v[..], &mut self.kv[..]));
            assemble(
                &self.asm,
                system,
                x,
                v,
                state.t,
                DT,
                DT * DT,
                &mut self.values,
                kv,
            );
        }
        self.values.iter().sum::<f64>() + self.kv.iter().sum::<f64>()
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("cloth-64", String::as_str);
    let reps: usize = args.get(1).map_or(Ok(400), |t| t.parse()).expect("reps");
    let rounds: usize = args.get(2).map_or(Ok(3), |t| t.parse()).expect("rounds");
    // Optional: only the variant with this label (for a profile).
    let only = args.get(3);
    let sc: &'static _ = Box::leak(Box::new(scene(name)));
    let (_, state) = warmed_stepper(sc, "linearized-backward-euler", DT, 5);
    let blocks = block_by_block(&sc.system);
    for round in 0..rounds {
        let variants = [
            ("pairs", &sc.system, true, 1),
            ("block-by-block", &blocks, true, 1),
            ("pairs-full", &sc.system, false, 1),
            ("pairs-two-at-once", &sc.system, true, 2),
        ];
        for (label, system, lower, threads) in variants {
            if only.is_some_and(|o| o != label) {
                continue;
            }
            let mut parts: Vec<Assembly> = (0..threads).map(|_| Assembly::new(system)).collect();
            let (cpu0, wall0) = (cpu_seconds(), Instant::now());
            let check = std::thread::scope(|scope| {
                let runs: Vec<_> = parts
                    .iter_mut()
                    .map(|part| scope.spawn(|| part.run(system, &state, reps, lower)))
                    .collect();
                runs.into_iter()
                    .map(|r| r.join().expect("assembly thread"))
                    .sum::<f64>()
                    / threads as f64
            });
            // Per assembly of one thread: CPU summed over the threads, wall as it passed.
            let n = (reps * threads) as f64;
            let cpu = (cpu_seconds() - cpu0) / n;
            let wall = wall0.elapsed().as_secs_f64() / reps as f64;
            println!(
                "{name} round {round} {label}: {:.3} ms cpu per assembly, {:.3} ms wall per \
                 assembly on each of {threads} thread(s), checksum {check:.12e}",
                1e3 * cpu,
                1e3 * wall
            );
        }
        // The fixed-order reduction a split assembly would add: one part's values added into
        // the other's, over the whole value array.
        if only.is_none_or(|o| o == "reduction") {
            let nnz = TangentAssembler::new(&sc.system, TangentMode::Definite)
                .expect("assembler")
                .pattern()
                .nnz();
            let (mut a, b) = (vec![1.0; nnz], vec![1e-3; nnz]);
            let cpu0 = cpu_seconds();
            for _ in 0..reps {
                for (x, y) in a.iter_mut().zip(&b) {
                    *x += y;
                }
                std::hint::black_box(&mut a);
            }
            let cpu = (cpu_seconds() - cpu0) / reps as f64;
            println!(
                "{name} round {round} reduction: {:.3} ms cpu per sum of two {nnz}-entry value arrays",
                1e3 * cpu
            );
        }
    }
}
