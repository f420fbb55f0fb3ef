//! The work-precision charts as chart inputs, drawn by the log-log chart of `timestep-charts`.
use crate::error::PrecisionError;
use crate::points::PointsFile;
use crate::sweep::Point;
use std::path::Path;
use timestep_charts::{plot_log_log, ChartError, Edge, FlaggedPoint, LogLogChart, LogLogSeries};
use timestep_stability::{method_look, StabilityError};

/// What the edge markers mean, under every chart.
const NOTE: &str = "x on the top edge: diverged run (no error); triangle on the bottom edge: \
                    error below what the reference resolves";

/// One chart of error against `x(point)`: resolved errors as lines, diverged and
/// unresolved points flagged on the edges, the reference's resolution as a dashed line.
fn error_chart(wp: &PointsFile, title: String, x_desc: &str, x: fn(&Point) -> f64) -> LogLogChart {
    let mut series = Vec::new();
    let mut flagged = Vec::new();
    for (k, method) in wp.methods().into_iter().enumerate() {
        let mut line = Vec::new();
        for p in wp.method_points(method) {
            match p.plotted_error() {
                Some(e) => line.push((x(p), e)),
                None => flagged.push(FlaggedPoint {
                    series: k,
                    x: x(p),
                    edge: if p.diverged { Edge::Top } else { Edge::Bottom },
                }),
            }
        }
        series.push(LogLogSeries {
            name: method.to_string(),
            points: line,
            look: method_look(method),
        });
    }
    LogLogChart {
        title,
        x_desc: x_desc.into(),
        y_desc: "max position error at t_end (m)".into(),
        series,
        flagged,
        floor: Some((
            wp.reference.resolved_error,
            format!("reference resolves {:.1e} m", wp.reference.resolved_error),
        )),
        note: NOTE.into(),
    }
}

/// The work-precision chart: error (m) against wall time (s), log-log, one line per method.
pub fn work_precision_chart(wp: &PointsFile) -> LogLogChart {
    error_chart(
        wp,
        format!(
            "{}: error against wall time, t_end = {} s",
            wp.scene, wp.t_end
        ),
        "wall time of the run, set-up included (s)",
        |p| p.seconds,
    )
}

/// Error (m) against dt (s), log-log, one line per method.
pub fn error_vs_dt_chart(wp: &PointsFile) -> LogLogChart {
    error_chart(
        wp,
        format!("{}: error against dt, t_end = {} s", wp.scene, wp.t_end),
        "dt (s)",
        |p| p.dt,
    )
}

/// A chart that could not be written, as the stability crate's plot error (as before the
/// charts had a crate of their own).
fn plot_error(e: ChartError) -> PrecisionError {
    PrecisionError::Stability(StabilityError::Plot {
        path: e.path,
        reason: e.reason,
    })
}

/// Write [`work_precision_chart`] as an SVG to `path`.
pub fn write_work_precision_svg(path: &Path, wp: &PointsFile) -> Result<(), PrecisionError> {
    plot_log_log(path, &work_precision_chart(wp)).map_err(plot_error)
}

/// Write [`error_vs_dt_chart`] as an SVG to `path`.
pub fn write_error_vs_dt_svg(path: &Path, wp: &PointsFile) -> Result<(), PrecisionError> {
    plot_log_log(path, &error_vs_dt_chart(wp)).map_err(plot_error)
}
