//! `timestep stability`: stability regions and boundary intercepts of the methods.
use anyhow::{Context, Result};
use clap::Args;
use serde::Serialize;
use serde_json::Value;
use std::path::{Path, PathBuf};
use timestep_integrators::{by_name, registry, Integrator};
use timestep_stability::{
    intercepts, plot_method, plot_overlay, Intercepts, Limit, MethodRegions, PlotWindow,
};

/// Arguments of `timestep stability`.
#[derive(Args, Debug)]
pub struct StabilityArgs {
    /// Method name (see `timestep methods`), or `all`.
    #[arg(long, default_value = "all", value_parser = crate::method_name::MethodName(true))]
    method: String,
    /// Write `<method>.svg` per method, `overlay.svg`, `intercepts.json` and `intercepts.md` here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the intercept table as JSON instead of Markdown.
    #[arg(long)]
    json: bool,
}

/// The methods `--method` names: one, or every registered one for `all`.
pub fn select_methods(name: &str) -> Result<Vec<Box<dyn Integrator>>> {
    if name == "all" {
        Ok(registry())
    } else {
        Ok(vec![by_name(name).context("--method (or `all`)")?])
    }
}

/// A limit as JSON: a number, `"inf"` where there is none, `0` where unstable for every
/// step, `null` where not applicable.
pub fn limit_json(limit: Limit) -> Value {
    match limit {
        Limit::Finite(0.0) => Value::from(0),
        Limit::Finite(v) => Value::from(v),
        Limit::Infinite => Value::from("inf"),
        Limit::NotApplicable => Value::Null,
    }
}

#[derive(Serialize)]
struct InterceptJson {
    method: &'static str,
    real_limit: Value,
    imag_limit: Value,
    oscillator_wdt_limit: Value,
}

fn to_json(list: &[Intercepts]) -> Vec<InterceptJson> {
    list.iter()
        .map(|i| InterceptJson {
            method: i.method,
            real_limit: limit_json(i.real_limit),
            imag_limit: limit_json(i.imag_limit),
            oscillator_wdt_limit: limit_json(i.oscillator_wdt_limit),
        })
        .collect()
}

/// The intercept table in Markdown.
pub fn markdown(list: &[Intercepts]) -> String {
    let mut s = String::from(
        "| method | kind | real-axis limit | imaginary-axis limit | oscillator w dt limit |\n\
         |---|---|---|---|---|\n",
    );
    let cell = |l: Limit| match l {
        Limit::Finite(0.0) => "0".to_string(),
        Limit::Finite(v) => format!("{v:.9}"),
        Limit::Infinite => "inf".into(),
        Limit::NotApplicable => "n/a".into(),
    };
    for i in list {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            i.method,
            i.kind.as_str(),
            cell(i.real_limit),
            cell(i.imag_limit),
            cell(i.oscillator_wdt_limit)
        ));
    }
    s
}

fn write_files(dir: &Path, methods: &[Box<dyn Integrator>], list: &[Intercepts]) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("--out {}", dir.display()))?;
    let window = PlotWindow::default();
    let mut regions = Vec::new();
    for m in methods {
        let r = MethodRegions::compute(m.as_ref(), &window)
            .with_context(|| format!("sampling the region of {}", m.info().name))?;
        plot_method(&dir.join(format!("{}.svg", r.name)), &r, &window)?;
        regions.push(r);
    }
    plot_overlay(&dir.join("overlay.svg"), &regions, &window)?;
    let json = serde_json::to_string_pretty(&to_json(list))?;
    std::fs::write(dir.join("intercepts.json"), json + "\n")
        .with_context(|| format!("writing {}", dir.join("intercepts.json").display()))?;
    std::fs::write(dir.join("intercepts.md"), markdown(list))
        .with_context(|| format!("writing {}", dir.join("intercepts.md").display()))?;
    Ok(())
}

/// Why the table leaves out the embedded pairs, naming them (`timestep stability` prints it
/// under the table).
pub fn pairs_left_out() -> String {
    format!(
        "The embedded pairs ({}) are left out: they choose each step by error control (`run --rtol/--atol`), so no fixed-step region describes their runs; see docs/stability.md.",
        timestep_integrators::pair_names().join(", ")
    )
}

/// `timestep stability`.
pub fn stability(args: &StabilityArgs) -> Result<()> {
    let methods = select_methods(&args.method)?;
    let list = methods
        .iter()
        .map(|m| intercepts(m.as_ref()).with_context(|| format!("probing {}", m.info().name)))
        .collect::<Result<Vec<_>>>()?;
    if let Some(dir) = &args.out {
        write_files(dir, &methods, &list)?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&to_json(&list))?);
    } else {
        print!("{}", markdown(&list));
        if args.method == "all" {
            println!("\n{}", pairs_left_out());
        }
        if let Some(dir) = &args.out {
            println!("\nwrote region plots and tables to {}", dir.display());
        }
    }
    Ok(())
}
