//! `timestep run`: one scene, one method, to t_end. The flags (`args`, their value checks in
//! `flags`), what a run takes from them (`inputs`), the times of a fixed-dt run's steps (`step_clock`), the progress line (`progress`), the fixed-dt run (`fixed`), the embedded
//! pairs' error-controlled run (`adaptive`), and the result both fill and print (`json`).
//! Imports go one way: this dispatcher, then the two runs, then the rest.
mod adaptive;
mod args;
mod fixed;
mod flags;
mod inputs;
mod json;
mod method_options;
mod progress;
mod step_clock;

use anyhow::Result;
pub use args::RunArgs;
pub use fixed::execute;
pub use flags::positive;
pub use flags::{Check, Checked};
pub use inputs::load_scene;
pub use json::Outcome;
use timestep_integrators::embedded_pair;

/// `timestep run`: the result is printed and written; the outcome says how to exit. With
/// `--threads N` the run happens in a rayon pool of N threads (the spring kernels split across
/// it; the implicit methods' factorizations take N threads too); without it in a pool of
/// rayon's default size (one thread per core, or `RAYON_NUM_THREADS`). The kernels split work
/// only inside a pool. The bits are the same for every count.
pub fn run(args: &RunArgs) -> Result<Outcome> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads.filter(|&n| n > 0) {
        pool = pool.num_threads(n);
    }
    pool.build()
        .map_err(|e| anyhow::anyhow!("--threads: no thread pool: {e}"))?
        .install(|| run_here(args))
}

/// [`run`] in the current rayon pool.
fn run_here(args: &RunArgs) -> Result<Outcome> {
    inputs::check_spring_lines(args)?;
    let scene = load_scene(&args.scene)?;
    if let Some(rk) = embedded_pair(&args.method) {
        return adaptive::run_pair(args, &scene, rk);
    }
    fixed::run_fixed(args, &scene)
}
