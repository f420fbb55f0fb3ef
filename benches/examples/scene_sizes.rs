//! Print the benchmark scenes' sizes as a Markdown table, from the scenes themselves:
//! `cargo run -p timestep-benches --example scene_sizes -- chain-16 cloth-16 ...`
//! (no arguments: every scene the benchmarks use). docs/benchmarks.md shows its output.
use timestep_benches::scene_size::SceneSize;

const BENCH_SCENES: [&str; 7] = [
    "chain-16",
    "chain-64",
    "cloth-16",
    "cloth-32",
    "cloth-64",
    "cloth-128",
    "cloth-4",
];

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let names: Vec<&str> = if args.is_empty() {
        BENCH_SCENES.to_vec()
    } else {
        args.iter().map(String::as_str).collect()
    };
    println!("| scene | particles | springs | free unknowns |");
    println!("|---|---|---|---|");
    for name in names {
        match timestep_scenes::load(name) {
            Ok(sc) => println!("{}", SceneSize::of(&sc).markdown_row(name)),
            Err(e) => {
                eprintln!("scene_sizes: {name}: {e}");
                std::process::exit(2);
            }
        }
    }
}
