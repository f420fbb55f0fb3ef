//! Print the boundary intercepts of every registered method.
use timestep_integrators::registry;
use timestep_stability::intercepts;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!(
        "{:<26} {:>14} {:>14} {:>14}",
        "method", "real", "imag", "oscillator w dt"
    );
    for method in registry() {
        let i = intercepts(method.as_ref())?;
        println!(
            "{:<26} {:>14} {:>14} {:>14}",
            i.method,
            i.real_limit.display(10),
            i.imag_limit.display(10),
            i.oscillator_wdt_limit.display(10)
        );
    }
    Ok(())
}
