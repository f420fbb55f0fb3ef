//! `timestep report --quick`: every number of the summary appears in the page at its place
//! (docs/report.md). A row of the summary (a method's, a candidate's, a point's) is found in
//! its section's table, by position when the table lists the rows in the summary's order and
//! by its first cell otherwise, and each of its numbers must be one of that row's cells; the
//! other numbers must be words of their own section's text (a label such as `dt = 0.1 s`).
//! The page may round: a cell matches a number written as the page writes it, or within the
//! rounding to 4 significant digits. Also the ledger's signs: energy change = numerical change
//! - physical loss, and the physical loss is never negative.
use crate::util::*;
use serde_json::Value;
use timestep_report::{format_number, TableFormat};

/// One `<section>` of the page: its tables (rows of cell texts, header row first) and the
/// words of everything outside them.
struct Section {
    tables: Vec<Vec<Vec<String>>>,
    words: Vec<String>,
}

/// Text of an HTML fragment: tags dropped, the page's entities decoded.
fn text_of(html: &str) -> String {
    let mut out = String::new();
    let mut in_tag = false;
    for c in html.chars() {
        match c {
            '<' => in_tag = true,
            '>' if in_tag => {
                in_tag = false;
                out.push(' ');
            }
            c if !in_tag => out.push(c),
            _ => {}
        }
    }
    out.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
        .replace("&quot;", "\"")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// The parts of `s` between each `open` (its first `>`) and the next `close`.
fn elements<'a>(s: &'a str, open: &str, close: &str) -> Vec<&'a str> {
    let mut out = Vec::new();
    let mut rest = s;
    while let Some(i) = rest.find(open) {
        let after = &rest[i + open.len()..];
        let start = after.find('>').map_or(0, |j| j + 1);
        let end = after.find(close).expect("an element is closed");
        out.push(&after[start..end]);
        rest = &after[end + close.len()..];
    }
    out
}

fn section(page: &str, id: &str) -> Section {
    let open = format!("<section id=\"{id}\">");
    let start = page
        .find(&open)
        .unwrap_or_else(|| panic!("no section {id}"));
    let body = &page[start..start + page[start..].find("</section>").unwrap()];
    let tables = elements(body, "<table", "</table>")
        .into_iter()
        .map(|t| {
            elements(t, "<tr", "</tr>")
                .into_iter()
                .map(|r| {
                    let cells = r
                        .replace("<th>", "<td>")
                        .replace("<th ", "<td ")
                        .replace("</th>", "</td>");
                    elements(&cells, "<td", "</td>")
                        .into_iter()
                        .map(text_of)
                        .collect()
                })
                .collect()
        })
        .collect();
    let mut outside = body.to_string();
    for t in elements(body, "<table", "</table>") {
        outside = outside.replacen(t, " ", 1);
    }
    let words = text_of(&outside)
        .split(|c: char| c.is_whitespace() || ",;:()=[]".contains(c))
        .map(|w| w.trim_end_matches('.').to_string())
        .filter(|w| !w.is_empty())
        .collect();
    Section { tables, words }
}

/// True when `text` (a cell, a part of one, a word) writes `x`: as the page writes numbers,
/// or rounded to 4 significant digits.
fn writes(text: &str, x: f64) -> bool {
    if text == format_number(x) {
        return true;
    }
    let t = text.trim_end_matches(" m").trim_start_matches('x');
    match t.parse::<f64>() {
        Ok(v) if v == x => true,
        // An energy within round-off of zero prints as 0 (its table's caption states the
        // bound, 64 f64 epsilons of the scene's energy scale: far under 1e-10 J here).
        Ok(v) if v == 0.0 && x.abs() < 1e-10 => true,
        Ok(v) if x.is_finite() && x != 0.0 => (v - x).abs() <= 5e-4 * x.abs(),
        _ => false,
    }
}

/// The pieces of a cell a number can be: the cell, its ` / ` halves, its words and the
/// value in `(... m)`.
fn pieces(cell: &str) -> Vec<String> {
    let mut out = vec![cell.to_string()];
    out.extend(cell.split(" / ").map(str::to_string));
    out.extend(
        cell.split(|c: char| c.is_whitespace() || "()".contains(c))
            .filter(|w| !w.is_empty())
            .map(str::to_string),
    );
    out
}

/// Every number directly in `object` (not in nested arrays or objects), with its key.
fn numbers_of(object: &Value) -> Vec<(String, f64)> {
    let o = object.as_object().unwrap();
    o.iter()
        .filter_map(|(k, v)| v.as_f64().map(|x| (k.clone(), x)))
        .collect()
}

/// Match each of `rows` (summary objects named by `key`) to a row of `table`, and each of
/// its numbers to a cell of that row (among `columns` when given). Returns the numbers matched.
fn match_rows(
    what: &str,
    rows: &[Value],
    key: &str,
    table: &[Vec<String>],
    columns: Option<&[usize]>,
) -> usize {
    let body = &table[1..];
    let name = |r: &Value| r[key].as_str().unwrap().to_string();
    let in_order = rows.len() == body.len() && rows.iter().zip(body).all(|(r, b)| b[0] == name(r));
    let mut matched = 0;
    for (i, r) in rows.iter().enumerate() {
        let row = if in_order {
            &body[i]
        } else {
            body.iter()
                .find(|b| b[0] == name(r))
                .unwrap_or_else(|| panic!("{what}: no row {} in {table:?}", name(r)))
        };
        for (k, x) in numbers_of(r) {
            let cells: Vec<&String> = match columns {
                Some(c) => c.iter().map(|&j| &row[j]).collect(),
                None => row[1..].iter().collect(),
            };
            assert!(
                cells.iter().any(|c| pieces(c).iter().any(|p| writes(p, x))),
                "{what}: {} {k} = {x} ({}) is in no cell of its row {row:?}",
                name(r),
                format_number(x)
            );
            matched += 1;
        }
    }
    matched
}

/// Every number in `v` outside the `skip` keys must be a word of `section`.
fn match_words(what: &str, v: &Value, skip: &[&str], s: &Section) -> usize {
    let mut matched = 0;
    match v {
        Value::Object(o) => {
            for (k, x) in o {
                if !skip.contains(&k.as_str()) {
                    matched += match_words(&format!("{what}.{k}"), x, skip, s);
                }
            }
        }
        Value::Array(a) => a
            .iter()
            .for_each(|x| matched += match_words(what, x, skip, s)),
        Value::Number(n) => {
            let x = n.as_f64().unwrap();
            assert!(
                s.words.iter().any(|w| writes(w, x)),
                "{what} = {x} ({}) is not a word of its section: {:?}",
                format_number(x),
                s.words
            );
            matched += 1;
        }
        _ => {}
    }
    matched
}

fn array<'a>(v: &'a Value, key: &str) -> &'a [Value] {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} is not an array"))
}

/// The tabulated rows of the summary at their places; the count of numbers matched.
fn match_tables(summary: &Value, page: &str) -> usize {
    let mut n = 0;
    let s = section(page, "methods");
    n += match_rows(
        "methods",
        array(&summary["methods"], "rows"),
        "method",
        &s.tables[0],
        None,
    );
    let s = section(page, "stability");
    let rows = array(&summary["stability"], "intercepts");
    n += match_rows("stability", rows, "method", &s.tables[0], None);
    let s = section(page, "stable-dt");
    for scene in summary["stable_dt"].as_array().unwrap() {
        let name = scene["scene"].as_str().unwrap();
        let header = &s.tables[0][0];
        let col = header
            .iter()
            .position(|h| h.starts_with(&format!("{name} ")))
            .unwrap_or_else(|| panic!("stable-dt: no column for {name}: {header:?}"));
        n += match_rows(
            name,
            array(scene, "methods"),
            "method",
            &s.tables[0],
            Some(&[col]),
        );
    }
    let s = section(page, "work-precision");
    for (k, wp) in summary["work_precision"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        let what = format!("work-precision {}", wp["scene"]);
        n += match_rows(
            &what,
            array(wp, "cheapest"),
            "level",
            &s.tables[2 * k],
            None,
        );
        n += match_rows(
            &what,
            array(wp, "points"),
            "method",
            &s.tables[2 * k + 1],
            None,
        );
    }
    let s = section(page, "frame-budget");
    n += match_rows(
        "frame-budget",
        array(&summary["frame_budget"], "rows"),
        "label",
        &s.tables[1],
        None,
    );
    for (id, key, rows) in [("energy", "energy", "runs"), ("ledger", "ledger", "rows")] {
        let s = section(page, id);
        for (k, part) in summary[key].as_array().unwrap().iter().enumerate() {
            n += match_rows(id, array(part, rows), "method", &s.tables[k], None);
        }
    }
    let s = section(page, "phase-portrait");
    n += match_rows(
        "phase-portrait",
        array(&summary["phase_portrait"], "runs"),
        "method",
        &s.tables[0],
        None,
    );
    let s = section(page, "failures");
    n += match_rows(
        "failures",
        array(&summary["failures"], "rows"),
        "method",
        &s.tables[0],
        None,
    );
    n
}

/// The numbers outside the tables, each a word of its section.
fn match_labels(summary: &Value, page: &str) -> usize {
    let tabulated = [
        "rows",
        "intercepts",
        "methods",
        "cheapest",
        "points",
        "runs",
        "seconds",
        "phases",
    ];
    let mut n = 0;
    for (id, key) in [
        ("methods", "methods"),
        ("stable-dt", "stable_dt"),
        ("work-precision", "work_precision"),
        ("frame-budget", "frame_budget"),
        ("energy", "energy"),
        ("phase-portrait", "phase_portrait"),
        ("failures", "failures"),
        ("ledger", "ledger"),
        ("replay", "replay"),
    ] {
        n += match_words(key, &summary[key], &tabulated, &section(page, id));
    }
    n
}

#[test]
fn every_number_of_the_summary_is_on_the_page_at_its_place() {
    let dir = temp_dir("report-numbers");
    let summary = timestep(&[
        "report",
        "--quick",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ])
    .json();
    let page = std::fs::read_to_string(dir.join("index.html")).unwrap();
    let mut cheapest_levels = summary.clone();
    for wp in cheapest_levels["work_precision"].as_array_mut().unwrap() {
        for c in wp["cheapest"].as_array_mut().unwrap() {
            // The level keys its row, written in its table's one format (either of two).
            let x = c["level"].as_f64().unwrap();
            let level = [TableFormat::Plain.text(x), TableFormat::Scientific.text(x)]
                .into_iter()
                .find(|t| page.contains(&format!("<tr><td>{t}</td>")))
                .unwrap_or_else(|| format_number(x));
            c["level"] = Value::String(level);
        }
    }
    let in_tables = match_tables(&cheapest_levels, &page);
    let in_labels = match_labels(&summary, &page);
    let mut all = 0usize;
    count_numbers(&summary, &mut all);
    assert!(
        in_tables > 300 && in_labels > 20,
        "{in_tables} in tables, {in_labels} in labels"
    );
    // Every number is accounted for but the wall-clock seconds of the run and its phases
    // and the cheapest levels (the key of their rows).
    let levels: usize = summary["work_precision"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| array(w, "cheapest").len())
        .sum();
    let phases = array(&summary, "phases").len() + 1;
    assert_eq!(
        in_tables + in_labels + levels + phases,
        all,
        "numbers left unmatched"
    );
    // The ledger's signs.
    for part in summary["ledger"].as_array().unwrap() {
        for r in array(part, "rows")
            .iter()
            .filter(|r| r["diverged_step"].is_null())
        {
            let f = |k: &str| r[k].as_f64().unwrap();
            let (change, numerical, physical) = (
                f("energy_change"),
                f("numerical_change"),
                f("physical_loss"),
            );
            assert!(physical >= 0.0, "{r}: damping gained energy");
            let scale = change.abs().max(numerical.abs()).max(physical);
            assert!(
                (change - (numerical - physical)).abs() <= 1e-3 * scale,
                "{r}: change != numerical - physical"
            );
        }
    }
    assert!(
        text_of(&page).contains("energy change = numerical change - physical loss"),
        "the ledger's formula"
    );
}

fn count_numbers(v: &Value, n: &mut usize) {
    match v {
        Value::Number(_) => *n += 1,
        Value::Array(a) => a.iter().for_each(|x| count_numbers(x, n)),
        Value::Object(o) => o.values().for_each(|x| count_numbers(x, n)),
        _ => {}
    }
}
