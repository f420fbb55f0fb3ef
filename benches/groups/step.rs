//! `step/{method}/{scene}`: the cost of one step, each method at a dt where it is stable.
use crate::case::{Body, Case, Group, Skipped};
use crate::{bench_pool, scene, stepping_body, warmed_stepper};
use std::cell::OnceCell;
use std::rc::Rc;
use std::time::Duration;
use timestep_integrators::{registry, MethodKind};
use timestep_stability::{analyse, predicted_dt, Limit, ModeAnalysis};

/// Scenes of the full run.
pub const SCENES: [&str; 5] = ["chain-64", "cloth-16", "cloth-32", "cloth-64", "cloth-128"];

/// Scenes on which the Newton methods (backward Euler, implicit midpoint, BDF2) are skipped.
pub const NEWTON_SKIPPED: [&str; 2] = ["cloth-64", "cloth-128"];

/// Fraction of the predicted explicit limit the explicit and symplectic methods step at.
pub const EXPLICIT_FRACTION: f64 = 0.5;

/// The dt (s) `method` steps `scene` at: half the predicted limit for explicit and
/// symplectic methods (never more than 1/60 s), 1/60 s for the implicit ones except
/// implicit midpoint at 1/120 s (it blows up on cloth-16 at 1/60 s, docs/methods.md) and
/// XPBD at 1/600 s (10 substeps per frame).
pub fn step_dt(kind: MethodKind, name: &str, predicted: Limit, omega_max: f64) -> f64 {
    const FRAME: f64 = 1.0 / 60.0;
    match (kind, name) {
        (MethodKind::Implicit, "implicit-midpoint") => FRAME / 2.0,
        // One XPBD step is one substep: a frame of 10 substeps.
        (MethodKind::Implicit, "xpbd") => FRAME / 10.0,
        (MethodKind::Implicit, _) => FRAME,
        _ => match predicted {
            Limit::Finite(p) if p > 0.0 => (EXPLICIT_FRACTION * p).min(FRAME),
            // Unstable at every dt in linear theory: a small step on the fastest mode.
            Limit::Finite(_) => (0.1 / omega_max).min(FRAME),
            Limit::Infinite | Limit::NotApplicable => FRAME,
        },
    }
}

/// The `step` group on `scenes`: every method, except the Newton methods on
/// [`NEWTON_SKIPPED`] scenes (0.3 s per step on cloth-64 and several seconds on cloth-128,
/// 8-10 factorizations each; `implicit_split` measures backward Euler on cloth-64).
pub fn group(scenes: &[&str]) -> Group {
    let mut cases = Vec::new();
    let mut skipped = Vec::new();
    for &name in scenes {
        let particles = scene(name).system.particle_count() as u64;
        // The mode analysis (seconds on cloth-128) waits for the first case of the scene that
        // is set up, so `-- --list` and filtered runs skip it.
        let analysis: Rc<OnceCell<ModeAnalysis>> = Rc::default();
        for method in registry() {
            let info = method.info();
            let id = format!("{}/{name}", info.name);
            let newton = info.kind == MethodKind::Implicit
                && info.name != "linearized-backward-euler"
                && method.iterations().is_none();
            if newton && NEWTON_SKIPPED.contains(&name) {
                skipped.push(Skipped {
                    id,
                    reason: "Newton method on a large cloth: 0.3 s to seconds per step".into(),
                });
                continue;
            }
            let (method_name, scene_name) = (info.name, name.to_string());
            let analysis = Rc::clone(&analysis);
            cases.push(Case::new(id, particles, move || {
                let a = analysis.get_or_init(|| {
                    analyse(&scene(&scene_name))
                        .unwrap_or_else(|e| panic!("mode analysis of {scene_name}: {e}"))
                });
                let predicted = predicted_dt(method.as_ref(), a.omega_max, a.zeta)
                    .unwrap_or_else(|e| panic!("predicted dt of {method_name}: {e}"));
                let dt = step_dt(info.kind, method_name, predicted, a.omega_max);
                step_body(&scene_name, method_name, dt, 2)
            }));
        }
    }
    Group {
        name: "step",
        cases,
        skipped,
        sample_size: 10,
        measurement: Duration::from_secs(3),
        flat: false,
    }
}

/// Time single steps of `method` on `scene_name` at `dt` from a state `warmup` steps in,
/// restarting from it every [`crate::RESTART`] steps (untimed).
pub fn step_body(scene_name: &str, method: &'static str, dt: f64, warmup: usize) -> Body {
    let sc = scene(scene_name);
    let (stepper, start) = warmed_stepper(&sc, method, dt, warmup);
    stepping_body(sc.system, stepper, start, dt, None)
}

/// [`step_body`] inside a rayon pool of `threads` threads (the spring kernels split from
/// `timestep_kernels::PARALLEL_MIN_SPRINGS` springs on, in a pool of two or more).
pub fn step_body_in_pool(
    scene_name: &str,
    method: &'static str,
    dt: f64,
    warmup: usize,
    threads: usize,
) -> Body {
    let pool = bench_pool(threads);
    let sc = scene(scene_name);
    let (stepper, start) = pool.install(|| warmed_stepper(&sc, method, dt, warmup));
    stepping_body(sc.system, stepper, start, dt, Some(pool))
}
