//! Stability: the overlay of every method's regions and the boundary intercepts.
use super::{Context, Section};
use crate::html::{command, escape, figure, table};
use crate::numbers::{LimitValue, TableFormat};
use crate::ReportError;
use rayon::prelude::*;
use serde::Serialize;
use timestep_stability::{intercepts, plot_overlay, MethodRegions, PlotWindow};

/// The overlay chart's file name.
pub const OVERLAY_SVG: &str = "stability-overlay.svg";

/// One method's intercepts.
#[derive(Debug, Clone, Serialize)]
pub struct InterceptRow {
    /// Method name.
    pub method: &'static str,
    /// Real-axis limit of `z = lambda dt`.
    pub real_limit: LimitValue,
    /// Imaginary-axis limit.
    pub imag_limit: LimitValue,
    /// Largest stable `w dt` on the undamped oscillator.
    pub oscillator_wdt_limit: LimitValue,
}

/// The stability section's figures.
#[derive(Debug, Clone, Serialize)]
pub struct StabilitySummary {
    /// The overlay chart.
    pub overlay: &'static str,
    /// Intercepts per method.
    pub intercepts: Vec<InterceptRow>,
}

/// Regions (in parallel across methods), the overlay and the intercept table.
pub fn build(ctx: &Context) -> Result<(StabilitySummary, Section), ReportError> {
    let window = PlotWindow {
        points: if ctx.plan.mode == "quick" { 61 } else { 161 },
        ..PlotWindow::default()
    };
    let bar = ctx.progress.phase("stability regions", ctx.methods.len());
    let results: Vec<_> = ctx
        .methods
        .par_iter()
        .map(|m| {
            let r = MethodRegions::compute(m.as_ref(), &window)
                .and_then(|regions| Ok((regions, intercepts(m.as_ref())?)));
            bar.inc(1);
            r
        })
        .collect();
    bar.finish_and_clear();
    let row = |i: timestep_stability::Intercepts| InterceptRow {
        method: i.method,
        real_limit: i.real_limit.into(),
        imag_limit: i.imag_limit.into(),
        oscillator_wdt_limit: i.oscillator_wdt_limit.into(),
    };
    let mut regions = Vec::new();
    let mut rows = Vec::new();
    for r in results {
        let (reg, i) = r?;
        regions.push(reg);
        rows.push(row(i));
    }
    // The embedded pairs as fixed-step methods (their higher-order weights): table only.
    for pair in timestep_integrators::embedded_pairs() {
        rows.push(row(intercepts(&pair)?));
    }
    plot_overlay(&ctx.file(OVERLAY_SVG), &regions, &window)?;
    let html = stability_html(&rows);
    Ok((
        StabilitySummary {
            overlay: OVERLAY_SVG,
            intercepts: rows,
        },
        Section {
            id: "stability",
            title: "Stability regions".into(),
            html,
        },
    ))
}

/// The section's text, the overlay and the intercept table.
fn stability_html(rows: &[InterceptRow]) -> String {
    let limits = |r: &InterceptRow| [r.real_limit, r.imag_limit, r.oscillator_wdt_limit];
    let f = TableFormat::of(rows.iter().flat_map(limits).map(LimitValue::value));
    let cells: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            let [real, imag, wdt] = limits(r).map(|l| f.limit(l));
            vec![escape(r.method), real, imag, wdt]
        })
        .collect();
    let mut html = String::from(
        "<p>Where one step of each method is stable. Left: the complex plane of \
         <code>z = &lambda; dt</code> (test equation <code>y' = &lambda; y</code>; partitioned \
         methods have no such form). Right: the damped oscillator over <code>w dt</code> and the \
         damping ratio <code>zeta</code>. Each boundary is where the spectral radius of the \
         amplification matrix is 1; the short ticks along it, in its colour, point into its \
         stable side (radius at most 1). For the explicit methods that is inside their closed \
         curves; backward Euler, linearized backward Euler, BDF2, XPBD and projective dynamics \
         are stable outside their curves (their unstable regions are the bounded ones, in the \
         right half plane), implicit midpoint on the left of the imaginary axis. The legend names \
         the curves that another method's identical curve hides. The table gives where each boundary crosses the \
         axes, for the embedded pairs too (bs3, dopri5, tsit5 stepping at a fixed dt with their \
         higher-order weights; not drawn) (dimensionless; inf: no limit, 0: unstable at every dt, n/a: no first-order form).</p>\n",
    );
    html.push_str(&figure(
        OVERLAY_SVG,
        "Stability boundaries of every method (axes dimensionless: Re z, Im z; w dt, zeta)",
    ));
    html.push_str(&table(
        &[
            "method",
            "real axis (Re z)",
            "imaginary axis (Im z)",
            "undamped oscillator (w dt)",
        ],
        &cells,
    ));
    html.push_str(&command("timestep stability --out stability"));
    html
}
