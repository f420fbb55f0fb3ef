//! Where a chart put its plot areas and its legend, recorded in the SVG as invisible boxes
//! (`<rect class="plot-area">`, `<rect class="legend">`), so that a test can check that no
//! legend covers data.
use crate::error::ChartError;
use plotters::coord::CoordTranslate;
use plotters::prelude::*;
use std::path::Path;

/// An axis-aligned box in pixels of the SVG, `x0 <= x1`, `y0 <= y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelBox {
    /// Left edge.
    pub x0: i32,
    /// Top edge.
    pub y0: i32,
    /// Right edge.
    pub x1: i32,
    /// Bottom edge.
    pub y1: i32,
}

impl PixelBox {
    /// The pixels a drawing area covers.
    pub(crate) fn of_area<DB: DrawingBackend, CT: CoordTranslate>(
        area: &DrawingArea<DB, CT>,
    ) -> Self {
        let (x, y) = area.get_pixel_range();
        Self {
            x0: x.start,
            y0: y.start,
            x1: x.end,
            y1: y.end,
        }
    }

    /// Whether the two boxes share interior pixels (touching edges do not count).
    pub fn overlaps(&self, other: &PixelBox) -> bool {
        self.x0 < other.x1 && other.x0 < self.x1 && self.y0 < other.y1 && other.y0 < self.y1
    }

    fn rect(&self, class: &str) -> String {
        format!(
            "<rect class=\"{class}\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"none\"/>\n",
            self.x0,
            self.y0,
            self.x1 - self.x0,
            self.y1 - self.y0
        )
    }
}

/// The boxes of one chart: its plot areas (one per panel) and its legend, if it has one.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Layout {
    /// The plot areas (inside the axes).
    pub plots: Vec<PixelBox>,
    /// The legend's frame.
    pub legend: Option<PixelBox>,
}

impl Layout {
    /// Append the boxes to the finished SVG at `path`, just before `</svg>`.
    pub(crate) fn record(&self, path: &Path) -> Result<(), ChartError> {
        let err = |e: &dyn std::fmt::Display| ChartError::new(path, e);
        let svg = std::fs::read_to_string(path).map_err(|e| err(&e))?;
        let end = svg
            .rfind("</svg>")
            .ok_or_else(|| err(&"no </svg> in the written chart"))?;
        let mut out = String::with_capacity(svg.len() + 256);
        out.push_str(&svg[..end]);
        for p in &self.plots {
            out.push_str(&p.rect("plot-area"));
        }
        if let Some(l) = &self.legend {
            out.push_str(&l.rect("legend"));
        }
        out.push_str(&svg[end..]);
        std::fs::write(path, out).map_err(|e| err(&e))
    }

    /// The boxes recorded in an SVG written by this crate (for tests of the charts).
    pub fn read(svg: &str) -> Layout {
        let mut layout = Layout::default();
        for part in svg.split("<rect class=\"").skip(1) {
            let attr = |name: &str| -> i32 {
                let key = format!(" {name}=\"");
                part.find(&key)
                    .and_then(|i| {
                        let rest = &part[i + key.len()..];
                        rest[..rest.find('"')?].parse().ok()
                    })
                    .unwrap_or(0)
            };
            let (x, y) = (attr("x"), attr("y"));
            let b = PixelBox {
                x0: x,
                y0: y,
                x1: x + attr("width"),
                y1: y + attr("height"),
            };
            if part.starts_with("plot-area\"") {
                layout.plots.push(b);
            } else if part.starts_with("legend\"") {
                layout.legend = Some(b);
            }
        }
        layout
    }
}
