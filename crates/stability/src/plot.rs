//! The regions a plot shows: the sampling windows and one method's sampled grids (drawn by
//! `plot_method` and `plot_overlay`, feature `charts`).
use crate::region::{complex_region, oscillator_region, RegionGrid};
use crate::StabilityError;
use timestep_integrators::Integrator;

/// The windows the regions are sampled and drawn on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotWindow {
    /// `Re z` range of the complex plane.
    pub re: (f64, f64),
    /// `Im z` range of the complex plane.
    pub im: (f64, f64),
    /// `w dt` range of the damped-oscillator plane.
    pub wdt: (f64, f64),
    /// `zeta` range of the damped-oscillator plane.
    pub zeta: (f64, f64),
    /// Grid points per axis (default 161).
    pub points: usize,
}

impl Default for PlotWindow {
    fn default() -> Self {
        Self {
            re: (-5.0, 3.0),
            im: (-4.0, 4.0),
            wdt: (0.0, 4.0),
            zeta: (0.0, 1.0),
            points: 161,
        }
    }
}

/// One method's sampled regions.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodRegions {
    /// Method name.
    pub name: String,
    /// Region in the complex `z = lambda dt` plane (none for partitioned methods).
    pub complex: Option<RegionGrid>,
    /// Region in the damped-oscillator `(w dt, zeta)` plane.
    pub oscillator: RegionGrid,
}

impl MethodRegions {
    /// Sample both regions of `method` on `window`.
    pub fn compute(method: &dyn Integrator, window: &PlotWindow) -> Result<Self, StabilityError> {
        let n = window.points;
        Ok(Self {
            name: method.info().name.to_string(),
            complex: complex_region(method, window.re, window.im, n, n)?,
            oscillator: oscillator_region(method, window.wdt, window.zeta, n, n / 2 + 1)?,
        })
    }
}
