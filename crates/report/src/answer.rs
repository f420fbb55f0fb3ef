//! The answer first: the short summary at the top of the page (issue 29, part 5), read from
//! the sections' figures (it computes nothing): for each standard cloth the report runs, the
//! frame-budget winner at each budget with its error, strain and KE ratio, the cheapest method
//! at 1e-2 and 1e-3 m, and the methods that fail at 1/60 s, each linked to its section.
use crate::html::escape;
use crate::numbers::format_number;
use crate::sections::frame_budget::BudgetRow;
use crate::Summary;
use timestep_precision::BUDGETS_MS;

/// The error levels (m) the summary names the cheapest method at.
pub const SUMMARY_LEVELS: [f64; 2] = [1e-2, 1e-3];

fn link(id: &str, text: &str) -> String {
    format!("<a href=\"#{id}\">{}</a>", escape(text))
}

/// One budget's line: the winner and its measures, or that nothing fits.
fn budget_line(budget: f64, winner: Option<&str>, rows: &[BudgetRow]) -> String {
    let Some(label) = winner else {
        return format!("{} ms: nothing fits", format_number(budget));
    };
    let opt = |x: Option<f64>| x.map_or("-".into(), format_number);
    match rows.iter().find(|r| r.label == label) {
        Some(r) => format!(
            "{} ms: <b>{}</b> (error {} m, strain {}, KE ratio {})",
            format_number(budget),
            escape(label),
            opt(r.error),
            format_number(r.max_strain),
            opt(r.kinetic_energy_ratio)
        ),
        None => format!("{} ms: <b>{}</b>", format_number(budget), escape(label)),
    }
}

/// The summary's HTML: a short list, every item linked to the section it comes from.
pub fn render(summary: &Summary) -> String {
    let fb = &summary.frame_budget;
    let budgets: Vec<String> = BUDGETS_MS
        .iter()
        .zip(&fb.winners)
        .map(|(b, w)| budget_line(*b, w.as_deref(), &fb.rows))
        .collect();
    let mut items = vec![format!(
        "<li><b>{}</b> at 60 fps, the best within a CPU budget per frame ({}): {}.</li>",
        escape(&fb.scene),
        link("frame-budget", "frame budget"),
        budgets.join("; ")
    )];
    for wp in summary
        .work_precision
        .iter()
        .filter(|w| w.scene.starts_with("cloth"))
    {
        let cheapest: Vec<String> = SUMMARY_LEVELS
            .iter()
            .map(|level| {
                let found = wp.cheapest.iter().find(|c| c.level == *level);
                let text = found.map_or("none reaches it".into(), |c| {
                    format!(
                        "<b>{}</b> (dt {} s, {} s)",
                        escape(&c.method),
                        format_number(c.dt),
                        format_number(c.seconds)
                    )
                });
                format!("{} m: {text}", format_number(*level))
            })
            .collect();
        items.push(format!(
            "<li><b>{}</b>, the cheapest method to an error ({}): {}.</li>",
            escape(&wp.scene),
            link("work-precision", "work-precision"),
            cheapest.join("; ")
        ));
    }
    let f = &summary.failures;
    let failing: Vec<&str> = f
        .rows
        .iter()
        .filter(|r| r.diverged_step.is_some())
        .map(|r| r.method)
        .collect();
    items.push(format!(
        "<li><b>{}</b> at dt = 1/60 s, the methods that fail ({}): {}.</li>",
        escape(f.scene),
        link("failures", "where methods fail"),
        if failing.is_empty() {
            "none".into()
        } else {
            escape(&failing.join(", "))
        }
    ));
    items.push(
        "<li><b>cloth-64</b> is not run here (its frame budget alone takes about 7 minutes); its \
         frame-budget figures come from <code>timestep advise --scene cloth-64 --budget-ms 1,4,16</code>.</li>"
            .into(),
    );
    format!(
        "<section id=\"summary\">\n<h2>Summary</h2>\n<ul>\n{}\n</ul>\n</section>\n",
        items.join("\n")
    )
}
