//! The reference solution: rk4 at a small dt, checked against dt/2, cached by scene content.
use crate::error::PrecisionError;
use crate::run::{run_once, RunOutcome};
use crate::scene_hash::scene_hash;
use crate::work_bound::run_step_bound;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use timestep_integrators::{by_name, Integrator};
use timestep_scenes::Scene;
use timestep_stability::{analyse, predicted_dt, Limit};

/// The method every reference is made with.
pub const REFERENCE_METHOD: &str = "rk4";

/// How a reference is made and when it counts as converged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReferenceOptions {
    /// First reference step (s); `None`: `min(max_dt, safety * rk4's predicted limit)`.
    pub dt: Option<f64>,
    /// Largest first reference step (s) (default 2^-10 = 9.77e-4 s).
    pub max_dt: f64,
    /// Fraction of rk4's predicted stable dt (from the fastest mode) for the first step
    /// (default 0.5).
    pub safety: f64,
    /// Target (m) for the check, the difference between the runs at dt and dt/2 (default
    /// 1e-9 m, so errors down to 1e-7 m, below the smallest level 1e-6 m of the cheapest
    /// table, are resolved). Raising it stops halving sooner.
    pub tolerance: f64,
    /// Halvings of dt while the check exceeds `tolerance` (default 8; each doubles the cost).
    pub max_halvings: usize,
    /// A check run longer than this (s) also ends the halving (default 30 s): it keeps the
    /// reference of big scenes affordable, at the price of a coarser resolution.
    pub budget: f64,
    /// Largest check (m) accepted once the halvings or the budget run out (default 1e-3 m);
    /// errors below 100 x the check are then reported unresolved. Above it:
    /// `ReferenceNotConverged`.
    pub max_check: f64,
}

impl Default for ReferenceOptions {
    fn default() -> Self {
        Self {
            dt: None,
            max_dt: 2f64.powi(-10),
            safety: 0.5,
            tolerance: 1e-9,
            max_halvings: 8,
            budget: 30.0,
            max_check: 1e-3,
        }
    }
}

/// Errors below `RESOLVED_FACTOR * check_difference` are not resolved by the reference: the
/// check must be at most 1% of any error that is plotted.
pub const RESOLVED_FACTOR: f64 = 100.0;

/// A converged reference run and how it was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    /// [`scene_hash`] of the scene it was made for.
    pub scene_hash: String,
    /// Scene name (for messages; the hash is the key).
    pub scene: String,
    /// Method (`rk4`).
    pub method: String,
    /// Reference step (s).
    pub dt: f64,
    /// Steps of the reference run.
    pub steps: usize,
    /// End time (s).
    pub t_end: f64,
    /// Positions at `t_end` (m), flat `3n`.
    pub positions: Vec<f64>,
    /// Total energy at `t_end` (J).
    pub energy: f64,
    /// The scene's energy scale (J), the denominator of relative energy errors.
    pub energy_scale: f64,
    /// Step of the check run (s), `dt / 2`.
    pub check_dt: f64,
    /// Max over particles of the position difference (m) between the runs at `dt` and `dt / 2`.
    pub check_difference: f64,
    /// Smallest error (m) the reference resolves: `RESOLVED_FACTOR * check_difference`.
    pub resolved_error: f64,
    /// Halvings of the first step it took to pass the check.
    pub halvings: usize,
    /// Every check made, `(dt, difference between the runs at dt and dt/2 in m)`, coarsest
    /// first (infinite where a run diverged).
    pub checks: Vec<(f64, f64)>,
    /// The options it was made with (a cached reference is reused only under the same).
    pub options: ReferenceOptions,
    /// One sentence: how it was made and what the check gave.
    pub description: String,
    /// True when this value was read from the cache rather than computed.
    #[serde(skip)]
    pub from_cache: bool,
}

/// Max over particles of the Euclidean distance (m) between two flat `3n` position vectors;
/// infinite when the lengths differ or a value is not finite.
pub fn max_particle_distance(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    let mut worst = 0.0f64;
    for (p, q) in a.chunks_exact(3).zip(b.chunks_exact(3)) {
        let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        if !d.is_finite() {
            return f64::INFINITY;
        }
        worst = worst.max(d);
    }
    worst
}

/// Max over particles of the Euclidean position error (m) of `positions` (flat `3n`, at
/// `t_end`) against the reference; infinite when the length is not the reference's or a
/// position is not finite.
pub fn position_error(reference: &Reference, positions: &[f64]) -> f64 {
    max_particle_distance(&reference.positions, positions)
}

/// Relative energy error at `t_end`: `|E - E_ref| / energy scale` of the scene.
pub fn energy_error(reference: &Reference, energy: f64) -> f64 {
    (energy - reference.energy).abs() / reference.energy_scale.max(f64::MIN_POSITIVE)
}

fn check_positive(option: &'static str, value: f64) -> Result<(), PrecisionError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(PrecisionError::InvalidOption {
            option,
            expected: "a positive finite number",
            value,
        })
    }
}

impl ReferenceOptions {
    /// Check every field; `t_end` is the run's end time (s).
    pub fn validate(&self, t_end: f64) -> Result<(), PrecisionError> {
        check_positive("t_end", t_end)?;
        if let Some(dt) = self.dt {
            check_positive("reference dt", dt)?;
        }
        check_positive("reference max_dt", self.max_dt)?;
        check_positive("reference safety", self.safety)?;
        check_positive("reference tolerance", self.tolerance)?;
        check_positive("reference budget", self.budget)?;
        check_positive("reference max_check", self.max_check)?;
        Ok(())
    }

    /// Most steps [`Reference::obtain`] may run for `scene` to `t_end`, counted before any
    /// run (a cached reference runs none): rk4 at the first dt and at each of the
    /// `max_halvings` halvings, each checked by a run at half its dt.
    pub fn step_bound(&self, scene: &Scene, t_end: f64) -> Result<f64, PrecisionError> {
        let dt = self.first_dt(scene, reference_method()?.as_ref())?;
        Ok((0..=self.max_halvings + 1)
            .map(|k| run_step_bound(scene.initial.t, t_end, dt / 2f64.powi(k as i32)))
            .sum())
    }

    /// The first reference step (s) for `scene`.
    fn first_dt(&self, scene: &Scene, rk4: &dyn Integrator) -> Result<f64, PrecisionError> {
        if let Some(dt) = self.dt {
            return Ok(dt);
        }
        let mode = analyse(scene)?;
        Ok(match predicted_dt(rk4, mode.omega_max, mode.zeta)? {
            Limit::Finite(p) if p > 0.0 => (self.safety * p).min(self.max_dt),
            _ => self.max_dt,
        })
    }
}

/// The reference's method, [`REFERENCE_METHOD`].
fn reference_method() -> Result<Box<dyn Integrator>, PrecisionError> {
    by_name(REFERENCE_METHOD).map_err(|e| PrecisionError::Run {
        method: REFERENCE_METHOD.into(),
        dt: 0.0,
        source: e.into(),
    })
}

/// Cache file of the reference of `hash` over `[0, t_end]`.
pub fn cache_path(dir: &Path, hash: &str, t_end: f64) -> PathBuf {
    dir.join(format!("reference-{hash}-t{t_end}.json"))
}

/// The first pair of reference runs, at `dt` and `dt / 2` (at once with `parallel`).
fn run_pair(
    scene: &Scene,
    rk4: &dyn Integrator,
    dt: f64,
    t_end: f64,
) -> Result<(RunOutcome, RunOutcome), PrecisionError> {
    let one = |h: f64| run_once(scene, rk4, h, t_end);
    #[cfg(feature = "parallel")]
    let (a, b) = rayon::join(|| one(dt), || one(dt / 2.0));
    #[cfg(not(feature = "parallel"))]
    let (a, b) = (one(dt), one(dt / 2.0));
    Ok((a?, b?))
}

impl Reference {
    /// Compute (or load from `cache_dir` when given and the hash matches).
    ///
    /// rk4 runs at `dt` and at `dt / 2`; while they differ by more than
    /// `opts.tolerance` (or either diverges) `dt` halves, at most `opts.max_halvings` times and
    /// not after a check run that took over `opts.budget` seconds. After that a check up to `opts.max_check` is accepted (errors below 100 x the check
    /// are then unresolved); above it the result is [`PrecisionError::ReferenceNotConverged`].
    /// A computed reference is written to `cache_dir`.
    pub fn obtain(
        scene: &Scene,
        t_end: f64,
        cache_dir: Option<&Path>,
        opts: &ReferenceOptions,
    ) -> Result<Reference, PrecisionError> {
        opts.validate(t_end)?;
        let hash = scene_hash(scene);
        if let Some(dir) = cache_dir {
            if let Some(r) = Self::load_cached(&cache_path(dir, &hash, t_end), &hash, t_end, opts) {
                return Ok(r);
            }
        }
        let reference = Self::compute(scene, &hash, t_end, opts)?;
        if let Some(dir) = cache_dir {
            reference.save(&cache_path(dir, &hash, t_end))?;
        }
        Ok(reference)
    }

    /// A cached reference at `path`, if it exists, parses and matches hash, t_end and options.
    fn load_cached(
        path: &Path,
        hash: &str,
        t_end: f64,
        opts: &ReferenceOptions,
    ) -> Option<Reference> {
        let text = std::fs::read_to_string(path).ok()?;
        let mut r: Reference = serde_json::from_str(&text).ok()?;
        let fits = r.scene_hash == hash && r.t_end == t_end && r.options == *opts;
        fits.then(|| {
            r.from_cache = true;
            r
        })
    }

    /// Write the reference as JSON to `path`, creating its directory if it is missing.
    pub fn save(&self, path: &Path) -> Result<(), PrecisionError> {
        let io = |at: &Path, source| PrecisionError::Io {
            path: at.display().to_string(),
            source,
        };
        let text = serde_json::to_string(self).map_err(|source| PrecisionError::Json {
            path: path.display().to_string(),
            source,
        })?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        }
        std::fs::write(path, text).map_err(|e| io(path, e))
    }

    fn compute(
        scene: &Scene,
        hash: &str,
        t_end: f64,
        opts: &ReferenceOptions,
    ) -> Result<Reference, PrecisionError> {
        let rk4 = reference_method()?;
        let mut dt = opts.first_dt(scene, rk4.as_ref())?;
        let (mut coarse, mut fine) = run_pair(scene, rk4.as_ref(), dt, t_end)?;
        let mut halvings = 0;
        let mut checks = Vec::new();
        loop {
            let diverged = coarse.summary.diverged() || fine.summary.diverged();
            let check = if diverged {
                f64::INFINITY
            } else {
                max_particle_distance(&coarse.state.x, &fine.state.x)
            };
            checks.push((dt, check));
            let last = halvings == opts.max_halvings || fine.seconds > opts.budget;
            if check <= opts.tolerance || (last && check <= opts.max_check) {
                return Ok(Self::from_runs(scene, hash, t_end, coarse, checks, opts));
            }
            if last {
                return Err(PrecisionError::ReferenceNotConverged {
                    scene: scene.name.clone(),
                    halvings,
                    dt,
                    check_difference: check,
                    allowed: opts.max_check,
                });
            }
            halvings += 1;
            dt /= 2.0;
            coarse = fine;
            fine = run_once(scene, rk4.as_ref(), dt / 2.0, t_end)?;
        }
    }

    fn from_runs(
        scene: &Scene,
        hash: &str,
        t_end: f64,
        run: RunOutcome,
        checks: Vec<(f64, f64)>,
        opts: &ReferenceOptions,
    ) -> Reference {
        // The last check is the one that passed; one check per halving before it.
        let halvings = checks.len().saturating_sub(1);
        let (dt, check) = checks.last().copied().unwrap_or((f64::NAN, f64::INFINITY));
        let resolved_error = RESOLVED_FACTOR * check;
        let description = format!(
            "{REFERENCE_METHOD} at dt = {dt:.6e} s ({} steps) to t = {t_end} s; the run at dt/2 \
             differs by {check:.3e} m (max over particles), so errors down to {resolved_error:.3e} m \
             (100x that) are resolved{}",
            run.summary.steps,
            match (halvings, check > opts.tolerance) {
                (0, false) => String::new(),
                (h, false) => format!("; {h} halving(s) of the first dt were needed"),
                (h, true) => format!(
                    "; above the {:.0e} m target after {h} halving(s), where halving stops \
                     (at most {} halvings, none after a check run over {} s)",
                    opts.tolerance, opts.max_halvings, opts.budget
                ),
            }
        );
        Reference {
            scene_hash: hash.to_string(),
            scene: scene.name.clone(),
            method: REFERENCE_METHOD.into(),
            dt,
            steps: run.summary.steps,
            t_end,
            energy: scene.system.total_energy(&run.state),
            energy_scale: scene.energy_scale(),
            positions: run.state.x,
            check_dt: dt / 2.0,
            check_difference: check,
            resolved_error,
            halvings,
            checks,
            options: *opts,
            description,
            from_cache: false,
        }
    }
}
