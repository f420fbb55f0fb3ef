//! How a scene's reference converges: the rk4 check at every halving of dt.
//! `cargo run --release -p timestep-precision --example reference -- chain-16 6`
use timestep_precision::{Reference, ReferenceOptions};
use timestep_scenes::load;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = load(args.first().map_or("pendulum", |s| s.as_str()))?;
    let opts = ReferenceOptions {
        max_halvings: args.get(1).map_or(Ok(6), |s| s.parse())?,
        tolerance: 1e-12,
        max_check: 1e3,
        ..ReferenceOptions::default()
    };
    let start = std::time::Instant::now();
    let r = Reference::obtain(&scene, scene.t_end, None, &opts)?;
    println!("{}: {}", scene.name, r.description);
    for (dt, check) in &r.checks {
        println!("dt {dt:.6e} s  |x(dt) - x(dt/2)| = {check:.3e} m");
    }
    println!("{:.1} s", start.elapsed().as_secs_f64());
    Ok(())
}
