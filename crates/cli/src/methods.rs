//! `timestep methods`: the registry as a table or JSON.
use anyhow::Result;
use clap::Args;
use serde::Serialize;
use timestep_integrators::Integrator;

/// Arguments of `timestep methods`.
#[derive(Args, Debug)]
pub struct MethodsArgs {
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct MethodJson {
    name: &'static str,
    order: u32,
    kind: &'static str,
    description: &'static str,
    /// True for the embedded pairs: error-controlled steps with --rtol/--atol in `run`.
    error_controlled: bool,
}

/// List every registered method.
pub fn methods(args: &MethodsArgs) -> Result<()> {
    let pairs = timestep_integrators::embedded_pairs();
    let list: Vec<MethodJson> = timestep_integrators::registry()
        .iter()
        .map(|m| (m.info(), false))
        .chain(pairs.iter().map(|m| (m.info(), true)))
        .map(|(info, error_controlled)| MethodJson {
            name: info.name,
            order: info.order,
            kind: info.kind.as_str(),
            description: info.description,
            error_controlled,
        })
        .collect();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&list)?);
    } else {
        println!(
            "{:<26} {:>5}  {:<10}  description",
            "method", "order", "kind"
        );
        for m in &list {
            println!(
                "{:<26} {:>5}  {:<10}  {}",
                m.name, m.order, m.kind, m.description
            );
        }
    }
    Ok(())
}
