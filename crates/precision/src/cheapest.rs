//! The cheapest method per error level, interpolated in log-log between measured points.
use crate::points::PointsFile;
use crate::sweep::Point;
use serde::{Deserialize, Serialize};

/// The error levels (m) of the cheapest table: 1e-1 down to 1e-6.
pub const ERROR_LEVELS: [f64; 6] = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6];

/// What one method needs to reach an error level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelCost {
    /// Method name.
    pub method: String,
    /// Step (s) at which it reaches the level.
    pub dt: f64,
    /// Wall time (s) of that run.
    pub seconds: f64,
    /// True when `dt` and `seconds` are interpolated in log-log between the two measured
    /// points around the level; false for a measured point (the first point already below it).
    pub interpolated: bool,
}

/// The cheapest method at one error level, and the runner-up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cheapest {
    /// Error level (m).
    pub level: f64,
    /// The fastest method reaching it.
    pub best: LevelCost,
    /// The second fastest, if another method reaches it.
    pub runner_up: Option<LevelCost>,
}

/// Where the error of `points` (one method, dt decreasing) first falls to `level` or below.
///
/// Between a point above the level `(t0, e0)` and the next one below `(t1, e1)`, with
/// `s = (ln level - ln e0) / (ln e1 - ln e0)`, the time is `exp(ln t0 + s (ln t1 - ln t0))`
/// and dt likewise. Diverged and unresolved points are skipped, and a point following one
/// also breaks the interpolation (it is then taken as measured).
pub fn level_cost(points: &[&Point], level: f64) -> Option<LevelCost> {
    let mut prev: Option<(&Point, f64)> = None;
    for p in points {
        let Some(e) = p.plotted_error() else {
            prev = None;
            continue;
        };
        if e <= level {
            let (dt, seconds, interpolated) = match prev {
                Some((q, eq)) if eq > level && e > 0.0 => {
                    let s = (level.ln() - eq.ln()) / (e.ln() - eq.ln());
                    let lerp = |a: f64, b: f64| (a.ln() + s * (b.ln() - a.ln())).exp();
                    (lerp(q.dt, p.dt), lerp(q.seconds, p.seconds), true)
                }
                _ => (p.dt, p.seconds, false),
            };
            return Some(LevelCost {
                method: p.method.clone(),
                dt,
                seconds,
                interpolated,
            });
        }
        prev = Some((p, e));
    }
    None
}

/// For each level in `levels` that some method reaches, the cheapest method and the runner-up.
pub fn cheapest(wp: &PointsFile, levels: &[f64]) -> Vec<Cheapest> {
    levels
        .iter()
        .filter_map(|&level| {
            let mut costs: Vec<LevelCost> = wp
                .methods()
                .into_iter()
                .filter_map(|m| level_cost(&wp.method_points(m).collect::<Vec<_>>(), level))
                .collect();
            costs.sort_by(|a, b| a.seconds.total_cmp(&b.seconds));
            let mut it = costs.into_iter();
            let best = it.next()?;
            Some(Cheapest {
                level,
                best,
                runner_up: it.next(),
            })
        })
        .collect()
}

fn cell(c: &LevelCost) -> String {
    format!(
        "`{}` | {:.3e}{} | {:.3e}{}",
        c.method,
        c.dt,
        if c.interpolated { "*" } else { "" },
        c.seconds,
        if c.interpolated { "*" } else { "" }
    )
}

/// `cheapest.md`: the table of [`cheapest`] over [`ERROR_LEVELS`], with how it was made.
pub fn cheapest_markdown(wp: &PointsFile) -> String {
    let rows = cheapest(wp, &ERROR_LEVELS);
    let mut out = format!(
        "# Cheapest method per error level: {}, t_end = {} s\n\n\
         Error: max over particles of the Euclidean position error at t_end (m) against the \
         reference: {}.\nTime: wall time of a whole run from the initial state, set-up \
         included, median of {} timed run(s) (1 for runs over 1 s). A `*` marks dt and time \
         interpolated in log-log between the two measured points around the level; unmarked \
         values are a measured point.\n\n\
         | error (m) | cheapest | dt (s) | time (s) | runner-up | dt (s) | time (s) |\n\
         |---|---|---|---|---|---|---|\n",
        wp.scene, wp.t_end, wp.reference.description, wp.repeats
    );
    for r in &rows {
        out.push_str(&format!(
            "| {:.0e} | {} | {} |\n",
            r.level,
            cell(&r.best),
            r.runner_up.as_ref().map_or("- | - | -".into(), cell)
        ));
    }
    let missed: Vec<String> = ERROR_LEVELS
        .iter()
        .filter(|l| !rows.iter().any(|r| r.level == **l))
        .map(|l| format!("{l:.0e}"))
        .collect();
    if !missed.is_empty() {
        out.push_str(&format!(
            "\nNo method reached: {} m (within the budget of {} s per run, and above the \
             reference's resolution {:.1e} m).\n",
            missed.join(", "),
            wp.budget,
            wp.reference.resolved_error
        ));
    }
    if !wp.stopped_early.is_empty() {
        out.push_str(&format!(
            "\nStopped early by the budget: {}.\n",
            wp.stopped_early.join(", ")
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(dt: f64, error: f64, seconds: f64) -> Point {
        Point {
            method: "m".into(),
            dt,
            steps: 0,
            error: Some(error),
            energy_error: Some(0.0),
            seconds,
            diverged: false,
            resolved: true,
            rtol: None,
            atol: None,
            iterations: None,
        }
    }

    #[test]
    fn a_power_law_is_interpolated_exactly_in_log_log() {
        // error = dt^2, time = 1e-3 / dt: the level 1e-5 sits at dt = sqrt(1e-5) exactly.
        let pts: Vec<Point> = (1..=6)
            .map(|k| {
                let dt = 0.1 / 2f64.powi(k);
                point(dt, dt * dt, 1e-3 / dt)
            })
            .collect();
        let refs: Vec<&Point> = pts.iter().collect();
        let c = level_cost(&refs, 1e-5).unwrap();
        assert!(c.interpolated);
        assert!((c.dt / 1e-5f64.sqrt() - 1.0).abs() < 1e-12, "{}", c.dt);
        assert!((c.seconds / (1e-3 / 1e-5f64.sqrt()) - 1.0).abs() < 1e-12);
        // Already below at the first point: that measured point, not an extrapolation.
        let c = level_cost(&refs, 1e-1).unwrap();
        assert!(!c.interpolated);
        assert_eq!(c.dt, pts[0].dt);
        assert!(level_cost(&refs, 1e-12).is_none());
    }

    #[test]
    fn diverged_points_never_count_or_bridge_an_interpolation() {
        let mut pts = [
            point(0.1, 1.0, 1.0),
            point(0.05, 0.5, 2.0),
            point(0.025, 1e-3, 4.0),
        ];
        pts[1].diverged = true;
        pts[1].error = None;
        let refs: Vec<&Point> = pts.iter().collect();
        let c = level_cost(&refs, 1e-2).unwrap();
        assert!(!c.interpolated, "interpolated across a diverged point");
        assert_eq!(c.dt, 0.025);
    }
}
