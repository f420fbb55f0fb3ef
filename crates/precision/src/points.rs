//! `points.json` and the other files of `--out`.
use crate::charts::{write_error_vs_dt_svg, write_work_precision_svg};
use crate::cheapest::cheapest_markdown;
use crate::error::PrecisionError;
use crate::sweep::{MethodStart, Point, WorkPrecision};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The reference as `points.json` describes it (without its positions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReferenceSummary {
    /// Method (`rk4`).
    pub method: String,
    /// Reference step (s).
    pub dt: f64,
    /// Steps of the reference run.
    pub steps: usize,
    /// Step of the check run (s).
    pub check_dt: f64,
    /// Max over particles of the difference (m) between the runs at dt and dt/2.
    pub check_difference: f64,
    /// Smallest error resolved (m), 100 x the check.
    pub resolved_error: f64,
    /// Halvings of the first dt.
    pub halvings: usize,
    /// Every check, `(dt, difference in m)`, coarsest first.
    pub checks: Vec<(f64, f64)>,
    /// How it was made and what the check gave.
    pub description: String,
}

/// The contents of `points.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointsFile {
    /// Scene name.
    pub scene: String,
    /// Hash of the scene's content.
    pub scene_hash: String,
    /// End time (s).
    pub t_end: f64,
    /// The reference.
    pub reference: ReferenceSummary,
    /// Budget per run (s).
    pub budget: f64,
    /// Timed runs per point.
    pub repeats: usize,
    /// Each method's start.
    pub starts: Vec<MethodStart>,
    /// Methods the budget stopped before their last point.
    pub stopped_early: Vec<String>,
    /// Every point: `{method, dt, steps, error, energy_error, seconds, diverged, resolved}`.
    pub points: Vec<Point>,
}

impl PointsFile {
    /// The points of `method`, dt decreasing.
    pub fn method_points<'a>(&'a self, method: &'a str) -> impl Iterator<Item = &'a Point> + 'a {
        crate::sweep::points_of(&self.points, method)
    }

    /// Method names in sweep order.
    pub fn methods(&self) -> Vec<&str> {
        self.starts.iter().map(|s| s.method.as_str()).collect()
    }

    /// Pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a PointsFile always serializes")
    }

    /// Parse `points.json` text.
    pub fn from_json(text: &str) -> Result<Self, PrecisionError> {
        serde_json::from_str(text).map_err(|source| PrecisionError::Json {
            path: "points.json".into(),
            source,
        })
    }
}

impl WorkPrecision {
    /// The `points.json` view of the sweep.
    pub fn points_file(&self) -> PointsFile {
        let r = &self.reference;
        PointsFile {
            scene: self.scene.clone(),
            scene_hash: r.scene_hash.clone(),
            t_end: self.t_end,
            reference: ReferenceSummary {
                method: r.method.clone(),
                dt: r.dt,
                steps: r.steps,
                check_dt: r.check_dt,
                check_difference: r.check_difference,
                resolved_error: r.resolved_error,
                halvings: r.halvings,
                checks: r.checks.clone(),
                description: r.description.clone(),
            },
            budget: self.budget,
            repeats: self.repeats,
            starts: self.starts.clone(),
            stopped_early: self.stopped_early.clone(),
            points: self.points.clone(),
        }
    }
}

/// Names of the files [`write_outputs`] writes, in order.
pub const OUTPUT_FILES: [&str; 4] = [
    "work-precision.svg",
    "error-vs-dt.svg",
    "points.json",
    "cheapest.md",
];

/// Write `work-precision.svg`, `error-vs-dt.svg`, `points.json` and `cheapest.md` into `dir`
/// (created if missing); returns their paths.
pub fn write_outputs(wp: &WorkPrecision, dir: &Path) -> Result<Vec<PathBuf>, PrecisionError> {
    write_outputs_from(&wp.points_file(), dir)
}

/// [`write_outputs`] from a `points.json` (redraws the charts and the table of a saved sweep).
pub fn write_outputs_from(file: &PointsFile, dir: &Path) -> Result<Vec<PathBuf>, PrecisionError> {
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |source| PrecisionError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let paths: Vec<PathBuf> = OUTPUT_FILES.iter().map(|f| dir.join(f)).collect();
    write_work_precision_svg(&paths[0], file)?;
    write_error_vs_dt_svg(&paths[1], file)?;
    std::fs::write(&paths[2], file.to_json()).map_err(io(&paths[2]))?;
    std::fs::write(&paths[3], cheapest_markdown(file)).map_err(io(&paths[3]))?;
    Ok(paths)
}
