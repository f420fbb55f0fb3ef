//! `at_stable_dt/{method}/{scene}/dt=...`: the wall time to simulate 1 s at 0.9 x the method's
//! measured stable dt (capped at 1/60 s), set-up and divergence monitoring included, as a
//! user of `timestep run` pays it. The limits come from `timestep-stability`, the code behind
//! `timestep dt-limit`, and are written to `target/criterion/stable-dt.json`; a later run
//! reuses that file while its key (scenes' content, methods, options, search code) matches.
use crate::case::{Body, Case, Group, Skipped};
use crate::scene;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use timestep_integrators::{by_name, registry, simulate, step_count};
use timestep_precision::{content_hash, run_options, scene_hash};
use timestep_stability::{dt_limits, Limit, MeasureOptions};

/// Scenes of the full run.
pub const SCENES: [&str; 3] = ["chain-16", "cloth-16", "cloth-32"];
/// Simulated time of one run (s).
pub const DURATION: f64 = 1.0;
/// Fraction of the measured limit the run steps at.
pub const FRACTION: f64 = 0.9;
/// Largest dt used (s): one frame at 60 Hz.
pub const CAP: f64 = 1.0 / 60.0;

/// The limit of one method on one scene and the dt its run uses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StableDt {
    /// Scene name.
    pub scene: String,
    /// Method name.
    pub method: String,
    /// Measured limit (s) as `timestep dt-limit --json` writes it: a number, or "inf".
    pub limit: serde_json::Value,
    /// The dt of the run, `min(0.9 limit, 1/60)` (s); `None` when skipped.
    pub dt: Option<f64>,
    /// Steps of the run to [`DURATION`].
    pub steps: Option<usize>,
    /// Why there is no run (limit 0: unstable at every dt).
    pub skipped: Option<String>,
}

/// One scene as the limits depend on it: its content hash and its `t_end` (the horizon of
/// the classification runs is at least `t_end`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneKey {
    /// Scene name.
    pub name: String,
    /// [`scene_hash`] of its content.
    pub hash: String,
    /// End time (s).
    pub t_end: f64,
}

/// Everything the measured limits depend on; `stable-dt.json` is reused only when its key
/// equals the key of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StableDtKey {
    /// The scenes, in order.
    pub scenes: Vec<SceneKey>,
    /// The registry's methods, in order, with their order of accuracy.
    pub methods: Vec<String>,
    /// The measurement options (`MeasureOptions::default()`, as Rust debug text).
    pub measure: String,
    /// [`content_hash`] of the workspace version and of the source of the limit search
    /// (timestep-stability's `measure.rs`, `limits.rs`, `modal.rs`).
    pub search_code: String,
}

/// The source text the limit search is built from, for [`StableDtKey::search_code`].
const SEARCH_SOURCES: [&str; 3] = [
    include_str!("../../crates/stability/src/measure.rs"),
    include_str!("../../crates/stability/src/limits.rs"),
    include_str!("../../crates/stability/src/modal.rs"),
];

impl StableDtKey {
    /// The key of a run on `scenes` with the registry and the default options.
    pub fn of(scenes: &[&str]) -> Self {
        let mut code = env!("CARGO_PKG_VERSION").to_string();
        SEARCH_SOURCES.iter().for_each(|s| code.push_str(s));
        Self {
            scenes: scenes
                .iter()
                .map(|&name| {
                    let sc = scene(name);
                    SceneKey {
                        name: name.to_string(),
                        hash: scene_hash(&sc),
                        t_end: sc.t_end,
                    }
                })
                .collect(),
            methods: registry()
                .iter()
                .map(|m| format!("{} order {}", m.info().name, m.order()))
                .collect(),
            measure: format!("{:?}", MeasureOptions::default()),
            search_code: content_hash(code.as_bytes()),
        }
    }
}

/// What `stable-dt.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StableDtFile {
    /// What the limits were measured from.
    pub key: StableDtKey,
    /// [`FRACTION`].
    pub fraction: f64,
    /// [`CAP`] (s).
    pub cap: f64,
    /// [`DURATION`] (s).
    pub duration: f64,
    /// One entry per (scene, method).
    pub limits: Vec<StableDt>,
}

/// The dt a run uses for a measured `limit`, or `None` when the method has no stable dt.
pub fn run_dt(limit: Limit) -> Option<f64> {
    match limit {
        Limit::Finite(v) if v > 0.0 => Some((FRACTION * v).min(CAP)),
        Limit::Finite(_) => None,
        Limit::Infinite | Limit::NotApplicable => Some(CAP),
    }
}

/// Measure every method's limit on each scene (rayon across methods, untimed).
pub fn stable_dts(scenes: &[&str]) -> Vec<StableDt> {
    let methods = registry();
    let mut out = Vec::new();
    for &name in scenes {
        let sc = scene(name);
        let report = dt_limits(&sc, &methods, &MeasureOptions::default(), &|_, _| {})
            .unwrap_or_else(|e| panic!("dt limits of {name}: {e}"));
        for m in report.methods {
            let dt = run_dt(m.dt_measured);
            out.push(StableDt {
                scene: name.to_string(),
                method: m.method.to_string(),
                limit: match m.dt_measured {
                    Limit::Finite(v) => serde_json::json!(v),
                    Limit::Infinite => serde_json::json!("inf"),
                    Limit::NotApplicable => serde_json::json!("n/a"),
                },
                dt,
                steps: dt.map(|dt| step_count(DURATION, dt)),
                skipped: dt
                    .is_none()
                    .then(|| "measured limit 0: unstable at every dt".to_string()),
            });
        }
    }
    out
}

/// `target/criterion/stable-dt.json` of this workspace (or of `CARGO_TARGET_DIR`).
pub fn default_json_path() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target"));
    target.join("criterion").join("stable-dt.json")
}

/// Write the limits measured with `key` as [`StableDtFile`] JSON to `path` (creating its
/// directory).
pub fn write_json(path: &Path, key: StableDtKey, limits: &[StableDt]) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let file = StableDtFile {
        key,
        fraction: FRACTION,
        cap: CAP,
        duration: DURATION,
        limits: limits.to_vec(),
    };
    let text = serde_json::to_string_pretty(&file).map_err(std::io::Error::other)?;
    std::fs::write(path, text + "\n")
}

/// The limits in `path` when it holds a [`StableDtFile`] whose key is `key` and whose
/// fraction, cap and duration are this group's; `None` otherwise (missing, unreadable, or
/// measured from other scenes, methods, options or code).
pub fn cached_limits(path: &Path, key: &StableDtKey) -> Option<Vec<StableDt>> {
    let text = std::fs::read_to_string(path).ok()?;
    let file: StableDtFile = serde_json::from_str(&text).ok()?;
    let fits = file.key == *key
        && file.fraction == FRACTION
        && file.cap == CAP
        && file.duration == DURATION;
    fits.then_some(file.limits)
}

/// The limits of `scenes`: from `json` when its key matches ([`cached_limits`]), else
/// measured ([`stable_dts`]) and written to `json`.
pub fn limits(scenes: &[&str], json: &Path) -> Vec<StableDt> {
    let key = StableDtKey::of(scenes);
    if let Some(limits) = cached_limits(json, &key) {
        return limits;
    }
    let limits = stable_dts(scenes);
    write_json(json, key, &limits).unwrap_or_else(|e| panic!("writing {}: {e}", json.display()));
    limits
}

/// The `at_stable_dt` group on `scenes`, its limits from or to `json` ([`limits`]; the full
/// run passes [`default_json_path`]).
pub fn group(scenes: &[&str], json: &Path) -> Group {
    let limits = limits(scenes, json);
    let mut cases = Vec::new();
    let mut skipped = Vec::new();
    for l in limits {
        let Some(dt) = l.dt else {
            skipped.push(Skipped {
                id: format!("{}/{}", l.method, l.scene),
                reason: l.skipped.unwrap_or_default(),
            });
            continue;
        };
        let particles = scene(&l.scene).system.particle_count() as u64;
        let id = format!("{}/{}/dt={dt:.4e}", l.method, l.scene);
        let (scene_name, method) = (l.scene, l.method);
        cases.push(Case::new(id, particles, move || {
            run_body(&scene_name, &method, dt)
        }));
    }
    Group {
        name: "at_stable_dt",
        cases,
        skipped,
        sample_size: 10,
        measurement: Duration::from_secs(10),
        flat: true,
    }
}

/// Time whole runs of `method` on `scene_name` from its initial state to [`DURATION`] at `dt`:
/// stepper set-up and `simulate` with its divergence test, as `timestep run` does.
/// Panics (naming the run) if a run diverges, since then the dt was not stable.
pub fn run_body(scene_name: &str, method: &str, dt: f64) -> Body {
    let sc = scene(scene_name);
    let integrator = by_name(method).unwrap_or_else(|e| panic!("{e}"));
    let method = integrator.info().name;
    let options = run_options(&sc, dt, DURATION);
    Box::new(move |iters| {
        let mut total = Duration::ZERO;
        for _ in 0..iters {
            let mut state = sc.initial.clone();
            let t0 = Instant::now();
            let mut stepper = integrator
                .init(&sc.system)
                .unwrap_or_else(|e| panic!("{method} on {}: {e}", sc.name));
            let summary = simulate(
                &sc.system,
                stepper.as_mut(),
                &mut state,
                &options,
                &mut |_, _| {},
            )
            .unwrap_or_else(|e| panic!("{method} on {} at dt {dt}: {e}", sc.name));
            total += t0.elapsed();
            assert!(
                !summary.diverged(),
                "{method} on {} diverged at dt {dt} (step {:?})",
                sc.name,
                summary.diverged_step
            );
        }
        total
    })
}
