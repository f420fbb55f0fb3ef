//! The page around the sections: head, style, table of contents.
use crate::html::escape;
use crate::numbers::format_number;
use crate::sections::Section;
use crate::{Plan, Summary};

/// The width of the page's column (px): charts wider than this are scaled down to it.
pub const PAGE_WIDTH_PX: u32 = 1100;

const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
table{border-collapse:collapse;margin:0.8em 0;font-size:0.9em}th,td{border:1px solid #ccc;padding:3px 8px;text-align:left}\
th{background:#f0f0f0}figure{margin:1em 0}figure img{max-width:100%;border:1px solid #eee}\
figcaption{font-size:0.85em;color:#555}p.cmd{font-size:0.85em;color:#555}p.cut{font-size:0.9em;color:#8a4b00;margin-top:-0.6em}code{background:#f6f6f6;padding:0 3px}\
.pair{display:flex;gap:1em;flex-wrap:wrap}.pair canvas{border:1px solid #ccc;background:#fff}nav a{margin-right:1em}#summary{background:#f7f9fc;border:1px solid #d8e0ea;padding:0.2em 1em}details{margin:0.6em 0}summary{cursor:pointer;color:#345}";

/// The whole page.
pub fn render(plan: &Plan, sections: &[Section], summary: &Summary) -> String {
    let seconds = summary.seconds;
    let mut h =
        String::from("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str("<title>timestep report</title>\n");
    h.push_str(&format!(
        "<style>body{{max-width:{PAGE_WIDTH_PX}px}}{STYLE}</style>\n"
    ));
    // Script errors are recorded on the page so that a headless browser check can see them.
    h.push_str(
        "<script>window.addEventListener('error', function (e) { \
         document.documentElement.setAttribute('data-script-error', String(e.message)); });</script>\n",
    );
    h.push_str("</head>\n<body>\n<h1>timestep report</h1>\n");
    h.push_str(&format!(
        "<p>Time integration for physics-based animation: every method of timestep on the \
         standard scenes (docs/scenes.md). This {} report took {} s. Regenerate it with \
         <code>cargo run --release -p timestep-cli -- report --out report{}</code>; every \
         table names the command that reproduces its numbers. How to read each section: \
         docs/report.md.</p>\n",
        plan.mode,
        format_number(seconds),
        plan.flag()
    ));
    let phases = |side_by_side: bool| -> String {
        let listed: Vec<String> = summary
            .phases
            .iter()
            .filter(|p| p.side_by_side == side_by_side)
            .map(|p| format!("{} {} s", escape(p.phase), format_number(p.seconds)))
            .collect();
        listed.join("; ")
    };
    h.push_str(&format!(
        "<p class=\"cmd\">Where the time went: side by side (untimed, the times overlap) {}; \
         then one at a time (timed) {}.</p>\n",
        phases(true),
        phases(false)
    ));
    h.push_str(&crate::answer::render(summary));
    h.push_str("<nav>");
    for s in sections {
        h.push_str(&format!("<a href=\"#{}\">{}</a>", s.id, escape(&s.title)));
    }
    h.push_str("</nav>\n");
    for s in sections {
        h.push_str(&format!(
            "<section id=\"{}\">\n<h2>{}</h2>\n{}</section>\n",
            s.id,
            escape(&s.title),
            s.html
        ));
    }
    h.push_str("</body>\n</html>\n");
    let out = std::path::Path::new(&summary.index)
        .parent()
        .unwrap_or(std::path::Path::new("."));
    crate::doc_links::link_docs(&h, out)
}
