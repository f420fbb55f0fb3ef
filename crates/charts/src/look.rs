//! One look per method: a colour of the palette, a marker and a dash per family, drawn the
//! same way in every chart and legend. Which method has which look is decided above this
//! crate (`timestep_stability::method_look`); this module only draws looks.
use crate::style::palette;
use plotters::coord::Shift;
use plotters::prelude::*;

/// The families of methods; each has its own marker and dash.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Family {
    /// Explicit Runge-Kutta methods: solid line, circles.
    Explicit,
    /// Symplectic (partitioned) explicit methods: long dashes, squares.
    Symplectic,
    /// Implicit methods solving a system per step: short dashes, diamonds.
    Implicit,
    /// Position-based methods (XPBD, projective dynamics): dots, triangles pointing down.
    PositionBased,
    /// Error-controlled embedded pairs: dash-dot, stars.
    ErrorControlled,
}

impl Family {
    /// Every family, in legend order.
    pub const ALL: [Family; 5] = [
        Family::Explicit,
        Family::Symplectic,
        Family::Implicit,
        Family::PositionBased,
        Family::ErrorControlled,
    ];

    /// The family's marker.
    pub fn marker(self) -> Marker {
        match self {
            Family::Explicit => Marker::Circle,
            Family::Symplectic => Marker::Square,
            Family::Implicit => Marker::Diamond,
            Family::PositionBased => Marker::TriangleDown,
            Family::ErrorControlled => Marker::Star,
        }
    }

    /// The family's dash.
    pub fn dash(self) -> Dash {
        match self {
            Family::Explicit => Dash::Solid,
            Family::Symplectic => Dash::Long,
            Family::Implicit => Dash::Short,
            Family::PositionBased => Dash::Dotted,
            Family::ErrorControlled => Dash::DashDot,
        }
    }
}

/// The shape drawn at a line's points (and in its legend sample).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Marker {
    /// A filled circle.
    Circle,
    /// A filled square.
    Square,
    /// A filled diamond.
    Diamond,
    /// A filled triangle pointing down.
    TriangleDown,
    /// A filled five-pointed star.
    Star,
}

/// The stroke pattern of a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dash {
    /// Unbroken.
    Solid,
    /// 14 px on, 5 off.
    Long,
    /// 6 px on, 4 off.
    Short,
    /// 2 px on, 4 off.
    Dotted,
    /// 12 on, 4 off, 2 on, 4 off.
    DashDot,
}

impl Dash {
    /// The on/off lengths (pixels) of one period; empty for a solid line.
    pub fn pattern(self) -> &'static [f64] {
        match self {
            Dash::Solid => &[],
            Dash::Long => &[14.0, 5.0],
            Dash::Short => &[6.0, 4.0],
            Dash::Dotted => &[2.0, 4.0],
            Dash::DashDot => &[12.0, 4.0, 2.0, 4.0],
        }
    }
}

/// How one method is drawn: its colour, marker and dash.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Look {
    /// Index into [`crate::PALETTE`].
    pub color: usize,
    /// Marker at its points.
    pub marker: Marker,
    /// Its line's dash.
    pub dash: Dash,
}

impl Look {
    /// Colour `color` of the palette with `family`'s marker and dash.
    pub fn new(color: usize, family: Family) -> Self {
        Self {
            color,
            marker: family.marker(),
            dash: family.dash(),
        }
    }

    /// Its colour as `(red, green, blue)`.
    pub fn rgb(&self) -> (u8, u8, u8) {
        let c = palette(self.color);
        (c.0, c.1, c.2)
    }
}

/// The vertices of `marker` around `(x, y)` with radius `r` (pixels); `None` for a circle.
fn polygon(marker: Marker, (x, y): (i32, i32), r: i32) -> Option<Vec<(i32, i32)>> {
    let at = |dx: f64, dy: f64| (x + dx.round() as i32, y + dy.round() as i32);
    let r = r as f64;
    match marker {
        Marker::Circle => None,
        Marker::Square => {
            let s = 0.85 * r;
            Some(vec![at(-s, -s), at(s, -s), at(s, s), at(-s, s)])
        }
        Marker::Diamond => Some(vec![
            at(0.0, -1.2 * r),
            at(r, 0.0),
            at(0.0, 1.2 * r),
            at(-r, 0.0),
        ]),
        Marker::TriangleDown => Some(vec![at(-r, -0.7 * r), at(r, -0.7 * r), at(0.0, 1.1 * r)]),
        Marker::Star => Some(
            (0..10)
                .map(|k| {
                    let a = std::f64::consts::PI * (k as f64 / 5.0 - 0.5);
                    let s = if k % 2 == 0 { 1.3 * r } else { 0.55 * r };
                    at(s * a.cos(), s * a.sin())
                })
                .collect(),
        ),
    }
}

/// Draw `look`'s marker at pixel `at` of `area` (absolute pixels when `area` is the root).
pub(crate) fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    look: &Look,
    at: (i32, i32),
    r: i32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let fill = palette(look.color).filled();
    match polygon(look.marker, at, r) {
        None => area.draw(&Circle::new(at, r, fill)),
        Some(points) => area.draw(&Polygon::new(points, fill)),
    }
}

/// The pieces of the polyline `points` (pixels) that `dash` draws: the whole line when solid.
pub(crate) fn dash_pieces(points: &[(i32, i32)], dash: Dash) -> Vec<Vec<(i32, i32)>> {
    let pattern = dash.pattern();
    if pattern.is_empty() || points.len() < 2 {
        return vec![points.to_vec()];
    }
    let mut pieces = Vec::new();
    let mut current: Vec<(i32, i32)> = vec![points[0]];
    let (mut k, mut left) = (0usize, pattern[0]);
    for w in points.windows(2) {
        let (a, b) = (
            (w[0].0 as f64, w[0].1 as f64),
            (w[1].0 as f64, w[1].1 as f64),
        );
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let mut t = 0.0;
        while len - t > left {
            t += left;
            let p = (
                (a.0 + (b.0 - a.0) * t / len).round() as i32,
                (a.1 + (b.1 - a.1) * t / len).round() as i32,
            );
            if k % 2 == 0 {
                current.push(p);
                pieces.push(std::mem::take(&mut current));
            } else {
                current = vec![p];
            }
            k = (k + 1) % pattern.len();
            left = pattern[k];
        }
        left -= len - t;
        if k % 2 == 0 {
            current.push(w[1]);
        }
    }
    if k % 2 == 0 && current.len() > 1 {
        pieces.push(current);
    }
    pieces
}

/// Draw the polyline `points` (pixels of `area`) in `look`'s colour and dash, `width` px wide.
pub(crate) fn draw_line<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    look: &Look,
    points: &[(i32, i32)],
    width: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let style = palette(look.color).stroke_width(width);
    for piece in dash_pieces(points, look.dash) {
        area.draw(&PathElement::new(piece, style))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dashes_cover_the_pattern_share_of_a_straight_line() {
        let line = [(0, 0), (100, 0), (190, 0)];
        for dash in [Dash::Long, Dash::Short, Dash::Dotted, Dash::DashDot] {
            let p = dash.pattern();
            let on: f64 = p.iter().step_by(2).sum();
            let period: f64 = p.iter().sum();
            let drawn: i32 = dash_pieces(&line, dash)
                .iter()
                .map(|piece| piece.last().unwrap().0 - piece[0].0)
                .sum();
            let want = 190.0 * on / period;
            assert!(
                (drawn as f64 - want).abs() <= on + 2.0,
                "{dash:?}: {drawn} px drawn, want about {want}"
            );
        }
        assert_eq!(dash_pieces(&line, Dash::Solid), vec![line.to_vec()]);
    }
}
