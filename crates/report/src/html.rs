//! Small HTML builders: escaping, tables, figures and the command that reproduces a number.
use std::fmt::Write as _;

/// Escape `&`, `<`, `>` and `"` for HTML text and attributes.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A table with a header row; cells are HTML already (escape text with [`escape`]).
pub fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    captioned_table("", header, rows)
}

/// [`table`] with a caption (plain text; none when empty).
pub fn captioned_table(caption: &str, header: &[&str], rows: &[Vec<String>]) -> String {
    let mut h = String::from("<table>\n");
    if !caption.is_empty() {
        let _ = writeln!(h, "<caption>{}</caption>", escape(caption));
    }
    h.push_str("<thead><tr>");
    for c in header {
        let _ = write!(h, "<th>{}</th>", escape(c));
    }
    h.push_str("</tr></thead>\n<tbody>\n");
    for row in rows {
        h.push_str("<tr>");
        for c in row {
            let _ = write!(h, "<td>{c}</td>");
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody>\n</table>\n");
    h
}

/// An SVG chart of the report directory with its caption.
pub fn figure(file: &str, caption: &str) -> String {
    format!(
        "<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>\n",
        escape(file),
        escape(caption),
        escape(caption)
    )
}

/// The command that reproduces what precedes it.
pub fn command(cmd: &str) -> String {
    format!(
        "<p class=\"cmd\">Reproduce: <code>{}</code></p>\n",
        escape(cmd)
    )
}

/// A command in a table cell.
pub fn code(cmd: &str) -> String {
    format!("<code>{}</code>", escape(cmd))
}

/// `--dt` as the CLI takes it (full precision, so the command reproduces the run exactly).
pub fn dt_flag(dt: f64) -> String {
    format!("{dt:?}")
}

/// The `timestep run ... --json` command of one run, in a table cell.
pub fn run_command(scene: &str, method: &str, dt: f64) -> String {
    code(&format!(
        "timestep run --scene {scene} --method {method} --dt {} --json",
        dt_flag(dt)
    ))
}
