//! Predicted and measured dt limits of some methods on a scene:
//! `cargo run -p timestep-stability --example dt_limit -- cloth-16 symplectic-euler rk4`.
use timestep_integrators::{by_name, registry, Integrator};
use timestep_scenes::load;
use timestep_stability::{dt_limits, MeasureOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = load(args.first().map_or("damped-oscillator", |s| s.as_str()))?;
    let methods: Vec<Box<dyn Integrator>> = if args.len() > 1 {
        args[1..]
            .iter()
            .map(|m| by_name(m))
            .collect::<Result<_, _>>()?
    } else {
        registry()
    };
    let start = std::time::Instant::now();
    let report = dt_limits(&scene, &methods, &MeasureOptions::default(), &|_, _| {})?;
    let a = &report.analysis;
    println!(
        "{}: w_max {:.6e} rad/s, zeta {:.4}, Gershgorin w {:.6e}, limiting springs {:?}, horizon {:.3} s",
        report.scene,
        a.omega_max,
        a.zeta,
        a.gershgorin_omega,
        a.limiting_springs(5),
        report.horizon
    );
    for m in &report.methods {
        println!(
            "{:<26} predicted {:>12}  measured {:>12}  gershgorin {:>12}  runs {:>3}  {:?}",
            m.method,
            m.dt_predicted.display(6),
            m.dt_measured.display(6),
            m.gershgorin_dt.display(6),
            m.measured.runs,
            m.measured.unstable.as_ref().map(|u| &u.1)
        );
    }
    println!("{:.2} s", start.elapsed().as_secs_f64());
    Ok(())
}
