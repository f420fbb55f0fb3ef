//! The SVG charts of timestep, in one style (palette, fonts, margins, legend box): log-log
//! line charts with edge-flagged points, line charts on linear axes, and two-panel region
//! figures. Plotters' SVG backend draws them; the crates above turn their data into these
//! chart inputs and know nothing of plotters.
#![warn(missing_docs)]

mod error;
mod lines;
mod log_log;
mod regions;
mod style;

pub use error::ChartError;
pub use lines::{plot_lines, ChartLine, LineChart};
pub use log_log::{plot_log_log, Edge, FlaggedPoint, LogLogChart, LogLogSeries};
pub use regions::{plot_regions, Cell, RegionFigure, RegionLayer, RegionPanel, RegionSide};
pub use style::PALETTE;

/// The crate README's example, run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

#[cfg(test)]
mod tests {
    use super::PALETTE;

    #[test]
    fn the_palette_has_no_colour_twice() {
        for (i, a) in PALETTE.iter().enumerate() {
            assert!(!PALETTE[..i].contains(a), "colour {i} repeats: {a:?}");
        }
    }
}
