//! Load a scene (builtin name or TOML file) and print a summary.
//!
//! `cargo run -p timestep-scenes --example load -- [NAME_OR_PATH]` (default `cloth-16`).

use std::process::ExitCode;

fn main() -> ExitCode {
    let name = std::env::args().nth(1).unwrap_or_else(|| "cloth-16".into());
    let scene = match timestep_scenes::load(&name) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    println!("scene        {}", scene.name);
    println!("particles    {}", scene.particle_count());
    println!("pinned       {:?}", scene.system.particles().pinned());
    println!("free dof     {}", scene.free_dof());
    println!("springs      {}", scene.springs.len());
    let forces: Vec<&str> = scene.system.force_list().iter().map(|f| f.name()).collect();
    println!("forces       {}", forces.join(", "));
    println!("t_end        {} s", scene.t_end);
    if let Some(dt) = scene.dt {
        println!("dt           {dt} s");
    }
    println!(
        "energy       {:.6} J",
        scene.system.total_energy(&scene.initial)
    );
    println!("energy scale {:.6} J", scene.energy_scale());
    if let Some(answer) = scene.known_answer {
        println!("known answer {answer:?}");
    }
    ExitCode::SUCCESS
}
