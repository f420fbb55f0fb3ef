//! The ranked candidates for stepping one 1/60 s frame of a scene, then the first two usable
//! candidates actually run for the frames of 1 s (set-up not timed) beside their predicted cost:
//! `cargo run --release -p timestep-advice --example advise -- cloth-16 [TOLERANCE_METRES]`.
//! The scene `cloth-16-stiff-spring` is docs/stability.md's cloth-16 with spring 119-120 at
//! k = 5e5 N/m.
use std::time::Instant;
use timestep_advice::{advise, limit_text, AdviceOptions, Candidate};
use timestep_integrators::by_name;
use timestep_scenes::{builtin, load, Scene};

fn scene(name: &str) -> Result<Scene, Box<dyn std::error::Error>> {
    if name != "cloth-16-stiff-spring" {
        return Ok(load(name)?);
    }
    let mut scene = builtin("cloth-16")?;
    let idx = scene
        .springs
        .iter()
        .position(|s| (s.i, s.j) == (119, 120))
        .ok_or("no spring 119-120")?;
    scene.springs[idx].k = 5e5;
    scene.system = scene.build_system()?;
    scene.name = name.into();
    Ok(scene)
}

/// Wall time (s) per simulated second of `c` run for the frames of 1 s.
fn measured(scene: &Scene, c: &Candidate, frame: f64) -> Result<f64, Box<dyn std::error::Error>> {
    let frames = (1.0 / frame).round().max(1.0) as usize;
    let mut stepper = by_name(c.method)?.init(&scene.system)?;
    let mut state = scene.initial.clone();
    let start = Instant::now();
    for _ in 0..frames * c.substeps {
        stepper.step(&scene.system, &mut state, c.dt)?;
    }
    Ok(start.elapsed().as_secs_f64() / (frames as f64 * frame))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = scene(args.first().map_or("cloth-16", |s| s.as_str()))?;
    let tolerance = args.get(1).map(|t| t.parse::<f64>()).transpose()?;
    let options = AdviceOptions {
        tolerance,
        ..AdviceOptions::default()
    };
    let advice = advise(&scene, &options)?;
    for c in &advice.candidates {
        println!(
            "{:>2} {:<26} {:>5} substeps  {} stable dt {:>11}  {:>11} s/s  {}: {}",
            c.rank,
            c.method,
            c.substeps,
            c.limit_source().as_str(),
            limit_text(c.limit_used()),
            c.cost_per_simulated_second
                .map_or("-".into(), |x| format!("{x:.3e}")),
            c.verdict.as_str(),
            c.why
        );
    }
    println!("{}", advice.recommendation_line());
    for c in advice
        .candidates
        .iter()
        .filter(|c| c.verdict.usable())
        .take(2)
    {
        let predicted = c.cost_per_simulated_second.unwrap_or(f64::NAN);
        let run = measured(&scene, c, advice.frame)?;
        println!(
            "measured {:<26} x {:>4}: {run:.3e} s per simulated second, predicted {predicted:.3e} \
             (predicted / measured {:.2})",
            c.method,
            c.substeps,
            predicted / run
        );
    }
    Ok(())
}
