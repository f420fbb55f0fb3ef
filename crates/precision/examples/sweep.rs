//! A work-precision sweep from each method's stable dt, charts written to
//! `target/work-precision/<scene>/`:
//! `cargo run -p timestep-precision --example sweep -- chain-8 symplectic-euler rk4`.
use timestep_integrators::{by_name, registry, Integrator};
use timestep_precision::{cheapest_markdown, sweep, write_outputs, SweepOptions};
use timestep_scenes::load;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = load(args.first().map_or("oscillator", |s| s.as_str()))?;
    let methods: Vec<Box<dyn Integrator>> = if args.len() > 1 {
        args[1..]
            .iter()
            .map(|m| by_name(m))
            .collect::<Result<_, _>>()?
    } else {
        registry()
    };
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../target/work-precision")
        .join(&scene.name);
    let opts = SweepOptions {
        budget: 1.0,
        cache_dir: Some(dir.clone()),
        ..SweepOptions::default()
    };
    std::fs::create_dir_all(&dir)?;
    let wp = sweep(&scene, &methods, &opts)?;
    for p in &wp.points {
        println!(
            "{:<26} dt {:.4e} s  error {:>10}  {:.4e} s{}",
            p.method,
            p.dt,
            p.error.map_or("-".into(), |e| format!("{e:.3e}")),
            p.seconds,
            if p.diverged { "  diverged" } else { "" }
        );
    }
    println!("\n{}", cheapest_markdown(&wp.points_file()));
    for path in write_outputs(&wp, &dir)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}
