//! The legend of every chart: a framed box in a column of its own beside the plot areas, so
//! it never covers data; curves that hide one another say so in it.
use crate::layout::PixelBox;
use crate::look::{draw_line, draw_marker, Look};
use crate::style::{DASH, LEGEND_FONT, NOTE_FONT};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// How an entry's sample is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Swatch {
    /// A method's line: its colour, dash and marker.
    Method(Look),
    /// A dashed line, 2 px, in the entry's colour (a reference).
    Dashed,
}

/// One entry: a sample, a name and an optional second line in smaller type.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LegendEntry {
    /// The name.
    pub name: String,
    /// Its colour.
    pub color: RGBColor,
    /// Its sample.
    pub swatch: Swatch,
    /// A note under the name (e.g. which curve hides it).
    pub note: Option<String>,
}

const ROW: i32 = 22;
const NOTE_ROW: i32 = 19;
const PAD: i32 = 8;
const SAMPLE: i32 = 36;

/// An estimate of a text's width in pixels at plotters' font `size` (drawn at size / 1.24):
/// 0.55 em per character, above the mean advance of sans-serif lower case with hyphens.
fn text_width(text: &str, size: u32) -> i32 {
    (0.55 * size as f64 / 1.24 * text.chars().count() as f64).ceil() as i32
}

/// The width (pixels) of the column that holds `entries`' legend.
pub(crate) fn legend_width(entries: &[LegendEntry]) -> u32 {
    let widest = entries
        .iter()
        .map(|e| {
            let note = e.note.as_deref().map_or(0, |n| text_width(n, NOTE_FONT));
            text_width(&e.name, LEGEND_FONT).max(note)
        })
        .max()
        .unwrap_or(0);
    (2 * PAD + SAMPLE + 8 + widest + PAD) as u32
}

/// Draw `entries` framed in `area` (a column beside the plot), the frame's top at the
/// absolute pixel row `top`; returns the frame's box (absolute pixels).
pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    top: i32,
) -> Result<Option<PixelBox>, DrawingAreaErrorKind<DB::ErrorType>> {
    if entries.is_empty() {
        return Ok(None);
    }
    let column = PixelBox::of_area(area);
    let y0 = top - column.y0;
    let height: i32 = entries
        .iter()
        .map(|e| ROW + if e.note.is_some() { NOTE_ROW } else { 0 })
        .sum::<i32>()
        + 2 * PAD;
    let width = column.x1 - column.x0 - 2 * PAD;
    let frame = [(PAD, y0), (PAD + width, y0 + height)];
    area.draw(&Rectangle::new(frame, WHITE.filled()))?;
    area.draw(&Rectangle::new(frame, BLACK.stroke_width(1)))?;
    let font = ("sans-serif", LEGEND_FONT);
    let note_font = ("sans-serif", NOTE_FONT)
        .into_font()
        .color(&RGBColor(80, 80, 80));
    let mut row = y0 + PAD + ROW / 2;
    let x = 2 * PAD;
    for e in entries {
        let style = e.color.stroke_width(2);
        let line = vec![(x, row), (x + SAMPLE, row)];
        match &e.swatch {
            Swatch::Method(look) => {
                draw_line(area, look, &line, 2)?;
                draw_marker(area, look, (x + SAMPLE / 2, row), 4)?;
            }
            Swatch::Dashed => area.draw(&DashedPathElement::new(line, DASH.0, DASH.1, style))?,
        }
        let text = x + SAMPLE + 8;
        area.draw(&Text::new(e.name.clone(), (text, row - 8), font))?;
        row += ROW;
        if let Some(note) = &e.note {
            area.draw(&Text::new(
                note.clone(),
                (text, row - 12),
                note_font.clone(),
            ))?;
            row += NOTE_ROW;
        }
    }
    Ok(Some(PixelBox {
        x0: column.x0 + PAD,
        y0: top,
        x1: column.x0 + PAD + width,
        y1: top + height,
    }))
}

/// For each curve, the last later curve identical to it within `tol` per axis (drawn over
/// it, so it hides it), or `None`. Empty curves hide nothing and are hidden by nothing.
pub(crate) fn hidden_under(curves: &[Vec<(f64, f64)>], tol: (f64, f64)) -> Vec<Option<usize>> {
    hidden_under_by(curves, |a, b| {
        !a.is_empty()
            && a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(p, q)| (p.0 - q.0).abs() <= tol.0 && (p.1 - q.1).abs() <= tol.1)
    })
}

/// [`hidden_under`] with its own test of "`b` covers `a`".
pub(crate) fn hidden_under_by(
    curves: &[Vec<(f64, f64)>],
    same: impl Fn(&[(f64, f64)], &[(f64, f64)]) -> bool,
) -> Vec<Option<usize>> {
    (0..curves.len())
        .map(|i| {
            (i + 1..curves.len())
                .rev()
                .find(|&j| same(&curves[i], &curves[j]))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_curves_are_found_and_different_ones_are_not() {
        let a: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, (i * i) as f64)).collect();
        let mut b = a.clone();
        b[4].1 += 0.5e-3;
        let mut c = a.clone();
        c[4].1 += 0.1;
        let curves = vec![a.clone(), b, c, a, Vec::new(), Vec::new()];
        // 0 is hidden by its last twin 3; 1 differs from 3 by less than the tolerance.
        let found = hidden_under(&curves, (1e-3, 1e-3));
        assert_eq!(found, vec![Some(3), Some(3), None, None, None, None]);
    }
}
