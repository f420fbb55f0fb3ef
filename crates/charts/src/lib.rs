//! The SVG charts of timestep, in one style (palette, fonts, margins, legend box): log-log
//! line charts with edge-flagged points, line charts on linear axes, and two-panel region
//! figures. Every legend sits in a column of its own beside the plot areas; each SVG records
//! both boxes ([`Layout::read`]). Plotters' SVG backend draws them; the crates above turn their data into these
//! chart inputs and know nothing of plotters. [`number_format`] is the one form of every
//! number a person reads in timestep's text outputs.
#![warn(missing_docs)]

mod error;
mod layout;
mod legend;
mod lines;
mod log_log;
mod look;
mod marks;
pub mod number_format;
mod regions;
mod style;
mod ticks;

pub use error::ChartError;
pub use layout::{Layout, PixelBox};
pub use lines::{plot_lines, ChartLine, LineChart};
pub use log_log::{plot_log_log, Edge, FlaggedPoint, LogLogChart, LogLogSeries};
pub use look::{Dash, Family, Look, Marker};
pub use regions::{plot_regions, Cell, RegionFigure, RegionLayer, RegionPanel, RegionSide};
pub use style::{PALETTE, REFERENCE};

/// The crate README's example, run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;

#[cfg(test)]
mod tests {
    use super::{PALETTE, REFERENCE};

    #[test]
    fn the_reference_colour_is_far_from_every_palette_colour() {
        let d = |a: (u8, u8, u8), b: (u8, u8, u8)| {
            let c = |x: u8, y: u8| (x as f64 - y as f64).powi(2);
            (c(a.0, b.0) + c(a.1, b.1) + c(a.2, b.2)).sqrt()
        };
        for (i, p) in PALETTE.iter().enumerate() {
            assert!(
                d(*p, REFERENCE) > 80.0,
                "colour {i} {p:?} is close to the reference"
            );
        }
    }

    #[test]
    fn the_palette_has_no_colour_twice() {
        for (i, a) in PALETTE.iter().enumerate() {
            assert!(!PALETTE[..i].contains(a), "colour {i} repeats: {a:?}");
        }
    }
}
