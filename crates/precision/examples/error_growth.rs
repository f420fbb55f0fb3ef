//! How the difference between a run at `dt` and one at `dt / 2` grows with time: the
//! sensitivity of a scene's motion to small errors (`docs/history/benchmarks-2026-12.md`, "Why
//! cloth-32's errors fall slowly").
//!
//! `cargo run --release -p timestep-precision --example error_growth -- cloth-32 rk4 8.6505e-5 0.25 0.5 0.75 1`
//!
//! For each end time, both runs go from the initial state to it; the line prints the max over
//! particles of the position difference (m), the worst particle and the growth factor from the
//! previous end time.
use timestep_integrators::by_name;
use timestep_precision::{max_particle_distance, run_once};
use timestep_scenes::load;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 4 {
        return Err("usage: error_growth SCENE METHOD DT T_END...".into());
    }
    let scene = load(&args[0])?;
    let method = by_name(&args[1])?;
    let dt: f64 = args[2].parse()?;
    let mut previous: Option<f64> = None;
    for t in &args[3..] {
        let t_end: f64 = t.parse()?;
        let coarse = run_once(&scene, method.as_ref(), dt, t_end)?;
        let fine = run_once(&scene, method.as_ref(), dt / 2.0, t_end)?;
        let (a, b) = (&coarse.state.x, &fine.state.x);
        let worst = (0..a.len() / 3)
            .map(|i| {
                (
                    i,
                    max_particle_distance(&a[3 * i..3 * i + 3], &b[3 * i..3 * i + 3]),
                )
            })
            .fold((0, 0.0), |w, p| if p.1 > w.1 { p } else { w });
        let d = max_particle_distance(a, b);
        let growth = previous.map_or(String::new(), |p| format!("  x{:.1}", d / p));
        println!(
            "t = {t_end:<6} |x(dt) - x(dt/2)| = {d:.3e} m (particle {}){growth}",
            worst.0
        );
        previous = Some(d);
    }
    Ok(())
}
