//! The stable dt of each standard scene per method, predicted and measured side by side.
use super::{scene, Context, Section};
use crate::html::{command, escape, table};
use crate::numbers::{format_number, LimitValue, TableFormat};
use crate::ReportError;
use serde::Serialize;
use timestep_stability::{dt_limits, DtLimitReport, Limit};

/// One scene's limits.
#[derive(Debug, Clone, Serialize)]
pub struct SceneLimits {
    /// Scene name.
    pub scene: String,
    /// Its fastest mode (rad/s).
    pub omega_max: f64,
    /// That mode's damping ratio.
    pub zeta: f64,
    /// Per method.
    pub methods: Vec<MethodLimit>,
}

/// Predicted and measured limits of one method (s).
#[derive(Debug, Clone, Serialize)]
pub struct MethodLimit {
    /// Method name.
    pub method: &'static str,
    /// From the fastest mode through the method's region (s).
    pub predicted: LimitValue,
    /// By bisection on the nonlinear scene (s).
    pub measured: LimitValue,
}

/// The measured limits, kept for the other sections.
pub struct Limits {
    /// The reports, in the order of [`crate::Plan::stable_scenes`].
    pub reports: Vec<DtLimitReport>,
}

impl Limits {
    /// The measured limit of `method` on `scene`.
    pub fn measured(&self, scene: &str, method: &str) -> Option<Limit> {
        let r = self.reports.iter().find(|r| r.scene == scene)?;
        r.methods
            .iter()
            .find(|m| m.method == method)
            .map(|m| m.dt_measured)
    }
}

/// Measure every scene's limits (bisection in parallel across methods, by the stability crate).
pub fn build(ctx: &Context) -> Result<(Vec<SceneLimits>, Limits, Section), ReportError> {
    let names = ctx.plan.stable_scenes();
    let bar = ctx.progress.phase("stable dt (bisection runs)", 0);
    let mut reports = Vec::new();
    for name in names {
        let s = scene(name)?;
        bar.set_message(format!("stable dt of {name}"));
        let report = dt_limits(&s, ctx.methods, &ctx.plan.measure, &|_, _| bar.inc(1))?;
        reports.push(report);
    }
    bar.finish_and_clear();
    let summary: Vec<SceneLimits> = reports
        .iter()
        .map(|r| SceneLimits {
            scene: r.scene.clone(),
            omega_max: r.analysis.omega_max,
            zeta: r.analysis.zeta,
            methods: r
                .methods
                .iter()
                .map(|m| MethodLimit {
                    method: m.method,
                    predicted: m.dt_predicted.into(),
                    measured: m.dt_measured.into(),
                })
                .collect(),
        })
        .collect();
    let html = stable_dt_html(ctx, &summary);
    Ok((
        summary,
        Limits { reports },
        Section {
            id: "stable-dt",
            title: "Stable dt per scene: predicted and measured".into(),
            html,
        },
    ))
}

/// The section's text and table: predicted and measured limits per method and scene.
fn stable_dt_html(ctx: &Context, summary: &[SceneLimits]) -> String {
    let names = ctx.plan.stable_scenes();
    let mut header = vec!["method".to_string()];
    for s in summary {
        header.push(format!("{} predicted / measured (s)", s.scene));
    }
    let f = TableFormat::of(
        summary
            .iter()
            .flat_map(|s| s.methods.iter())
            .flat_map(|l| [l.predicted.value(), l.measured.value()]),
    );
    let rows: Vec<Vec<String>> = ctx
        .methods
        .iter()
        .enumerate()
        .map(|(k, m)| {
            let mut row = vec![escape(m.info().name)];
            for s in summary {
                let l = &s.methods[k];
                row.push(format!(
                    "{} / {}",
                    f.limit(l.predicted),
                    f.limit(l.measured)
                ));
            }
            row
        })
        .collect();
    let header_refs: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut html = String::from(
        "<p>The largest stable dt (s) of each scene per method: <em>predicted</em> from the \
         scene's fastest mode through the method's region, <em>measured</em> by bisection on \
         the nonlinear scene (inf: no limit found, 0: unstable at every dt). Where the two \
         differ, linear theory misses something: see docs/stability.md.</p>\n",
    );
    html.push_str(&table(&header_refs, &rows));
    let modes: Vec<String> = summary
        .iter()
        .map(|s| {
            format!(
                "{}: w = {} rad/s, zeta = {}",
                escape(&s.scene),
                format_number(s.omega_max),
                format_number(s.zeta)
            )
        })
        .collect();
    html.push_str(&format!("<p>Fastest modes: {}.</p>\n", modes.join("; ")));
    for name in names {
        html.push_str(&command(&format!(
            "timestep dt-limit --scene {name} --periods {}",
            ctx.plan.measure.periods
        )));
    }
    html
}
