//! The advice on the stiff-spring cloth of docs/stability.md (cloth-16, spring 119-120 at
//! k = 5e5 N/m): `cargo run -p timestep-advice --example stiff_cloth`.
use timestep_advice::{advise, limit_text, AdviceOptions};
use timestep_scenes::builtin;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut scene = builtin("cloth-16")?;
    let idx = scene
        .springs
        .iter()
        .position(|s| (s.i, s.j) == (119, 120))
        .ok_or("no spring 119-120")?;
    scene.springs[idx].k = 5e5;
    scene.system = scene.build_system()?;
    let advice = advise(&scene, &AdviceOptions::default())?;
    for c in &advice.candidates {
        println!(
            "{:>2} {:<26} {:>5} substeps  stable dt {:>11}  {:>11} s/s  {}: {}",
            c.rank,
            c.method,
            c.substeps,
            limit_text(c.stable_dt),
            c.cost_per_simulated_second
                .map_or("-".into(), |x| format!("{x:.3e}")),
            c.verdict.as_str(),
            c.why
        );
    }
    println!("{}", advice.recommendation_line());
    Ok(())
}
