//! Boundary intercepts of the stability regions: scan, then bisect the first crossing.
use crate::probe::{first_order_method, oscillator_radius, probed_r, STABLE_TOL};
use crate::StabilityError;
use num_complex::Complex64;
use timestep_integrators::{Integrator, MethodKind};

/// A stability limit: a finite bound, none (unconditionally stable), or not applicable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Limit {
    /// A finite limit; 0 means unstable for every step > 0.
    Finite(f64),
    /// No limit on the sampled range: unconditionally stable there.
    Infinite,
    /// The question does not apply (the complex axes of a partitioned method).
    NotApplicable,
}

impl Limit {
    /// The finite value, if any.
    pub fn value(self) -> Option<f64> {
        match self {
            Limit::Finite(v) => Some(v),
            _ => None,
        }
    }

    /// Multiply a finite limit by `factor` (keeps `+0`).
    pub fn scaled(self, factor: f64) -> Limit {
        match self {
            Limit::Finite(0.0) => Limit::Finite(0.0),
            Limit::Finite(v) => Limit::Finite(v * factor),
            other => other,
        }
    }

    /// `inf`, `n/a`, or the number with `digits` significant digits.
    pub fn display(self, digits: usize) -> String {
        match self {
            Limit::Finite(0.0) => "0".into(),
            Limit::Finite(v) => format!("{v:.digits$e}", digits = digits.saturating_sub(1)),
            Limit::Infinite => "inf".into(),
            Limit::NotApplicable => "n/a".into(),
        }
    }
}

/// Where an axis scan looks: from `s_min` (a method unstable there counts as unstable for every
/// step, limit 0) to `s_max` (stable up to there counts as unconditionally stable).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanOptions {
    /// Smallest scaled step probed (default 1e-2).
    pub s_min: f64,
    /// Largest scaled step probed (default 1e4).
    pub s_max: f64,
    /// Scan points per decade before bisection (default 50; features narrower than
    /// about 5% of their distance from 0 can be missed).
    pub per_decade: usize,
    /// Relative width at which bisection stops (default 1e-14).
    pub rel_tol: f64,
}

impl Default for ScanOptions {
    fn default() -> Self {
        Self {
            s_min: 1e-2,
            s_max: 1e4,
            per_decade: 50,
            rel_tol: 1e-14,
        }
    }
}

/// The largest `s` such that `radius(s') <= 1 + STABLE_TOL` for every sampled `s' <= s`:
/// scan geometrically from `s_min`, then bisect the first crossing.
pub fn axis_limit(
    radius: &mut dyn FnMut(f64) -> Result<f64, StabilityError>,
    options: &ScanOptions,
) -> Result<Limit, StabilityError> {
    let stable = |r: f64| r <= 1.0 + STABLE_TOL;
    if !stable(radius(options.s_min)?) {
        return Ok(Limit::Finite(0.0));
    }
    let decades = (options.s_max / options.s_min).log10();
    let n = (decades * options.per_decade as f64).ceil() as usize;
    let ratio = (options.s_max / options.s_min).powf(1.0 / n as f64);
    let mut lo = options.s_min;
    for k in 1..=n {
        let s = options.s_min * ratio.powi(k as i32);
        if stable(radius(s)?) {
            lo = s;
            continue;
        }
        let mut hi = s;
        while hi - lo > options.rel_tol * hi {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if stable(radius(mid)?) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        return Ok(Limit::Finite(0.5 * (lo + hi)));
    }
    Ok(Limit::Infinite)
}

/// The largest stable `w dt` of `method` on the damped oscillator with damping ratio `zeta`.
pub fn oscillator_limit(method: &dyn Integrator, zeta: f64) -> Result<Limit, StabilityError> {
    axis_limit(
        &mut |s| oscillator_radius(method, s, zeta),
        &ScanOptions::default(),
    )
}

/// The boundary intercepts of one method's stability region.
#[derive(Debug, Clone, PartialEq)]
pub struct Intercepts {
    /// Method name.
    pub method: &'static str,
    /// Method kind.
    pub kind: MethodKind,
    /// Real-axis limit of `z = lambda dt` (negative), `Infinite`, 0, or not applicable.
    pub real_limit: Limit,
    /// Imaginary-axis limit (non-negative), `Infinite`, 0, or not applicable.
    pub imag_limit: Limit,
    /// Largest stable `w dt` on the undamped oscillator.
    pub oscillator_wdt_limit: Limit,
    /// Where the axis limits come from.
    pub source: AxisSource,
}

/// How a method's axis limits were probed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AxisSource {
    /// `y' = lambda y` as a real 2x2 system, stepped by the Runge-Kutta `step_ode`.
    ScalarTest,
    /// The damped oscillator in velocity form: `zeta = 0` gives the imaginary axis and
    /// `zeta = 1` (double eigenvalue `-w`) the real axis; valid because the method applied
    /// to a linear second-order system is the same method on `y = (x, v)`.
    Oscillator,
    /// A partitioned method: no first-order form, complex axes not applicable.
    None,
}

/// Real- and imaginary-axis limits and the undamped-oscillator limit of `method`.
pub fn intercepts(method: &dyn Integrator) -> Result<Intercepts, StabilityError> {
    let info = method.info();
    let options = ScanOptions::default();
    let (real, imag, source) = if let Some(rk) = first_order_method(info.name) {
        let real = axis_limit(
            &mut |s| Ok(probed_r(&rk, Complex64::new(-s, 0.0)).norm()),
            &options,
        )?;
        let imag = axis_limit(
            &mut |s| Ok(probed_r(&rk, Complex64::new(0.0, s)).norm()),
            &options,
        )?;
        (real, imag, AxisSource::ScalarTest)
    } else if info.kind == MethodKind::Implicit {
        let real = oscillator_limit(method, 1.0)?;
        let imag = oscillator_limit(method, 0.0)?;
        (real, imag, AxisSource::Oscillator)
    } else {
        (Limit::NotApplicable, Limit::NotApplicable, AxisSource::None)
    };
    Ok(Intercepts {
        method: info.name,
        kind: info.kind,
        real_limit: real.scaled(-1.0),
        imag_limit: imag,
        oscillator_wdt_limit: oscillator_limit(method, 0.0)?,
        source,
    })
}
