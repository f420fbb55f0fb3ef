//! CPU time of one thread (from /proc/thread-self/schedstat, so a loaded machine's waiting is
//! left out) per XPBD substep on cloth-64 in scene and coloured order, with tethers, and of the
//! tether pass alone (docs/benchmarks.md, "Kernels: XPBD and tethers").
//!
//!     cargo run --release -p timestep-benches --example xpbd_kernels_cpu -- [SCENE] [STEPS]
use timestep_benches::{scene, warmed};
use timestep_integrators::{ConstraintOrder, Xpbd};
use timestep_kernels::{Colouring, Tethers};
use timestep_model::ForceKind;

/// Nanoseconds this thread has run on a CPU.
fn thread_cpu_ns() -> u64 {
    let stat = std::fs::read_to_string("/proc/thread-self/schedstat").expect("schedstat");
    stat.split_whitespace()
        .next()
        .and_then(|t| t.parse().ok())
        .expect("run time in ns")
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("cloth-64", String::as_str);
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(200);
    let sc = scene(name);
    let dt = 1.0 / 600.0;
    let (mut i, mut j) = (Vec::new(), Vec::new());
    for force in sc.system.force_list() {
        if let ForceKind::Springs(list) | ForceKind::DampedSprings { springs: list, .. } =
            force.kind()
        {
            i.extend(list.iter().map(|s| s.i as u32));
            j.extend(list.iter().map(|s| s.j as u32));
        }
    }
    let colouring = Colouring::greedy(&i, &j);
    let sizes: Vec<usize> = (0..colouring.colours())
        .map(|c| colouring.range(c).len())
        .collect();
    println!(
        "{name}: {} springs in {} colours of {sizes:?}",
        i.len(),
        sizes.len()
    );
    for round in 0..3 {
        for (label, order, tethers) in [
            ("scene", ConstraintOrder::Scene, None),
            ("coloured", ConstraintOrder::Coloured, None),
            ("scene+tethers", ConstraintOrder::Scene, Some(1.0)),
            ("coloured+tethers", ConstraintOrder::Coloured, Some(1.0)),
        ] {
            let method = Xpbd {
                order,
                tethers,
                ..Xpbd::default()
            };
            let (mut stepper, mut state) = warmed(&sc, &method, dt, 2);
            let t0 = thread_cpu_ns();
            for _ in 0..steps {
                stepper.step(&sc.system, &mut state, dt).expect("a step");
            }
            let us = (thread_cpu_ns() - t0) as f64 / steps as f64 / 1e3;
            println!("round {round} {name} xpbd substep {label}: {us:.1} us CPU");
        }
        let (_, stretched) = warmed(&sc, &Xpbd::default(), dt, 60);
        let w = sc.system.particles().inverse_masses();
        let tethers = Tethers::new(&sc.initial.x, w, 1.0);
        let mut x = stretched.x.clone();
        let t0 = thread_cpu_ns();
        for _ in 0..steps * 10 {
            x.copy_from_slice(&stretched.x);
            std::hint::black_box(&mut x);
        }
        let copy = thread_cpu_ns() - t0;
        let t0 = thread_cpu_ns();
        for _ in 0..steps * 10 {
            x.copy_from_slice(&stretched.x);
            tethers.project(&mut x);
            std::hint::black_box(&mut x);
        }
        let both = thread_cpu_ns() - t0;
        let ns = (both.saturating_sub(copy)) as f64 / (steps * 10) as f64;
        println!(
            "round {round} {name} tether pass ({} tethers): {:.1} us CPU, {:.2} ns per tether",
            tethers.len(),
            ns / 1e3,
            ns / tethers.len() as f64
        );
    }
}
