//! The ranked candidates for stepping one 1/60 s frame of a scene:
//! `cargo run -p timestep-advice --example advise -- cloth-16 [TOLERANCE_METRES]`.
use timestep_advice::{advise, limit_text, AdviceOptions};
use timestep_scenes::load;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = load(args.first().map_or("cloth-16", |s| s.as_str()))?;
    let tolerance = args.get(1).map(|t| t.parse::<f64>()).transpose()?;
    let options = AdviceOptions {
        tolerance,
        ..AdviceOptions::default()
    };
    let advice = advise(&scene, &options)?;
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
