//! `timestep report --quick`: the page, its sections, its charts and its numbers.
use crate::util::*;
use std::path::Path;
use timestep_report::{format_number, TableFormat, SECTION_IDS};

/// Every number in a JSON value.
fn numbers(v: &serde_json::Value, out: &mut Vec<f64>) {
    match v {
        serde_json::Value::Number(n) => out.push(n.as_f64().unwrap()),
        serde_json::Value::Array(a) => a.iter().for_each(|x| numbers(x, out)),
        serde_json::Value::Object(o) => o.values().for_each(|x| numbers(x, out)),
        _ => {}
    }
}

fn svgs(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .collect();
    v.sort();
    v
}

#[test]
fn quick_report_has_every_section_chart_and_number() {
    let dir = temp_dir("report-quick");
    // An existing directory is updated in place: unrelated files stay.
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let run = timestep(&[
        "report",
        "--quick",
        "--json",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let summary = run.json();
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "mine"
    );
    let page = std::fs::read_to_string(dir.join("index.html")).expect("index.html");
    for id in SECTION_IDS {
        assert!(
            page.contains(&format!("<section id=\"{id}\">")),
            "section {id} missing"
        );
    }
    assert_eq!(
        summary["sections"].as_array().unwrap().len(),
        SECTION_IDS.len()
    );
    // The untimed phases ran side by side and are marked so; the page lists them apart from
    // the timed ones, which ran one at a time after them (docs/report.md).
    let phases = summary["phases"].as_array().unwrap();
    let side = |name: &str| {
        let p = phases.iter().find(|p| p["phase"] == name).expect(name);
        p["side_by_side"].as_bool().unwrap()
    };
    assert!(side("stable dt (bisection)") && side("work-precision references"));
    assert!(!side("work-precision (timed)") && !side("frame budget (timed)"));
    let side_by_side = page
        .find("side by side (untimed")
        .expect("the untimed phases");
    let timed = page
        .find("then one at a time (timed)")
        .expect("the timed phases");
    let stable = page
        .find("stable dt (bisection) ")
        .expect("stable dt's time");
    assert!(side_by_side < stable && stable < timed);
    // The JSON on stdout is the summary written beside the page.
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(file, summary);
    // Every chart parses as XML, and every chart the page shows exists.
    let charts = svgs(&dir);
    assert!(charts.len() >= 12, "{charts:?}");
    for svg in &charts {
        let text = std::fs::read_to_string(svg).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{svg:?}: {e}"));
        chart_is_readable(svg, &doc);
    }
    // No two texts of a chart overlap; every series a chart draws has its legend entry.
    crate::charts::charts_read_cleanly(&charts);
    // Heun and midpoint share R(z) = 1 + z + z^2/2, backward Euler and its linearized form
    // R(z) = 1/(1 - z): the overlay's legend says which curve hides which.
    let overlay = std::fs::read_to_string(dir.join("stability-overlay.svg")).unwrap();
    let entry = |name: &str| {
        overlay
            .find(&format!("\n{name}\n"))
            .unwrap_or_else(|| panic!("{name}"))
    };
    let note = |under: &str| overlay.find(&format!("hidden under {under}")).unwrap();
    assert!(note("midpoint") > entry("heun") && note("midpoint") < entry("midpoint"));
    assert!(note("projective-dynamics") > entry("backward-euler"));
    for part in page.split("<img src=\"").skip(1) {
        let file = &part[..part.find('"').unwrap()];
        assert!(dir.join(file).exists(), "page shows missing {file}");
    }
    full_precision(&summary);
    pairs_in_tables(&summary, &page);
    doc_references_are_links(&dir, &page);
    cut_short_sweeps_are_named(&summary, &page);
    // Every number of the summary appears in the page, as the page writes numbers: in its
    // prose form or in one of the two table formats; an energy within round-off of zero
    // (under 1e-10 J here; each table's caption states its bound) prints as 0.
    let mut all = Vec::new();
    numbers(&summary, &mut all);
    assert!(all.len() > 200, "only {} numbers", all.len());
    let missing: Vec<String> = all
        .iter()
        .filter(|&&x| x.abs() >= 1e-10)
        .filter(|&&x| {
            let texts = [
                format_number(x),
                TableFormat::Plain.text(x),
                TableFormat::Scientific.text(x),
            ];
            !texts.iter().any(|t| page.contains(t.as_str()))
        })
        .map(|&x| format_number(x))
        .collect();
    assert!(missing.is_empty(), "numbers not on the page: {missing:?}");
    // No network: no external scripts, styles or images.
    assert!(!page.contains("http://") && !page.contains("https://"));
    // What the page says: forward Euler grows the oscillator's energy, backward Euler damps it.
    let runs = &summary["energy"][0]["runs"];
    let final_energy = |m: &str| {
        runs.as_array()
            .unwrap()
            .iter()
            .find(|r| r["method"] == m)
            .unwrap()["energy_final"]
            .as_f64()
            .unwrap()
    };
    assert!(final_energy("forward-euler") > 0.5 && final_energy("backward-euler") < 0.5);
    // The embedded pairs join every work-precision sweep, and tightening the tolerance
    // lowers the error.
    for wp in summary["work_precision"].as_array().unwrap() {
        for pair in ["bs3", "dopri5", "tsit5"] {
            let errors: Vec<f64> = wp["points"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|p| p["method"] == pair)
                .filter_map(|p| p["error"].as_f64())
                .collect();
            // A run over the sweep's time budget ends the method's sweep, and the summary
            // says so (a loaded machine can end one at its first point).
            let stopped = wp["stopped_early"]
                .as_array()
                .is_some_and(|s| s.iter().any(|m| m == pair));
            if errors.len() < 2 && stopped {
                assert_eq!(errors.len(), 1, "{pair} on {}: {errors:?}", wp["scene"]);
                continue;
            }
            assert!(errors.len() >= 2, "{pair} on {}: {errors:?}", wp["scene"]);
            assert!(
                errors.last() < errors.first(),
                "{pair} on {}: {errors:?}",
                wp["scene"]
            );
        }
    }
    // The replay: a scrubber and a frame counter per panel, pinned particles listed, the
    // cloth's faces the (n - 1)^2 cells of its grid.
    let panels = 2 * summary["replay"]["scenes"].as_array().unwrap().len();
    assert_eq!(page.matches("<input type=\"range\"").count(), panels);
    assert_eq!(page.matches("class=\"frame\">frame 0 /").count(), panels);
    let cloth = &summary["replay"]["scenes"][0];
    assert_eq!(
        (cloth["scene"].as_str(), cloth["faces"].as_u64()),
        (Some("cloth-6"), Some(25))
    );
    assert_eq!(cloth["pinned"], serde_json::json!([0, 5]));
    assert_eq!(
        summary["replay"]["scenes"][1]["pinned"],
        serde_json::json!([0])
    );
    // The replay's failing method fails, the other holds.
    for s in summary["replay"]["scenes"].as_array().unwrap() {
        assert!(
            s["diverged_step"][0].is_null() && s["diverged_step"][1].is_number(),
            "{s}"
        );
    }
}

/// A box `[x0, y0, x1, y1]` of an SVG rect.
fn rect_box(n: roxmltree::Node) -> [f64; 4] {
    let a = |k: &str| n.attribute(k).unwrap().parse::<f64>().unwrap();
    [a("x"), a("y"), a("x") + a("width"), a("y") + a("height")]
}

/// One chart of the report: its legend (if any) lies outside every plot area, every text is
/// at least 11 px tall at the page's width, and no tick reads `-0.0`.
fn chart_is_readable(svg: &Path, doc: &roxmltree::Document) {
    let root = doc.root_element();
    let width: f64 = root.attribute("width").unwrap().parse().unwrap();
    let boxes = |class: &str| -> Vec<[f64; 4]> {
        root.descendants()
            .filter(|n| n.has_tag_name("rect") && n.attribute("class") == Some(class))
            .map(rect_box)
            .collect()
    };
    let plots = boxes("plot-area");
    assert!(!plots.is_empty(), "{svg:?}: no plot area recorded");
    for legend in boxes("legend") {
        for p in &plots {
            let overlap =
                legend[0] < p[2] && p[0] < legend[2] && legend[1] < p[3] && p[1] < legend[3];
            assert!(
                !overlap,
                "{svg:?}: legend {legend:?} overlaps plot area {p:?}"
            );
        }
    }
    let scale = (timestep_report::PAGE_WIDTH_PX as f64 / width).min(1.0);
    for t in root.descendants().filter(|n| n.has_tag_name("text")) {
        let size: f64 = t.attribute("font-size").unwrap().parse().unwrap();
        let label = t.text().unwrap_or("").trim();
        assert!(
            size * scale >= 11.0,
            "{svg:?}: {label:?} is {:.1} px on the page",
            size * scale
        );
        let zero = label
            .trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.');
        assert!(!(label.starts_with('-') && zero), "{svg:?}: tick {label:?}");
    }
}

/// The methods and stability tables have a row for each embedded pair; a pair's intercepts
/// are the library's (dopri5 at a fixed dt is stable to about -3.3 on the real axis).
fn pairs_in_tables(summary: &serde_json::Value, page: &str) {
    let row = |table: &serde_json::Value, m: &str| {
        table
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["method"] == m)
            .unwrap_or_else(|| panic!("no row for {m}"))
            .clone()
    };
    for pair in ["bs3", "dopri5", "tsit5"] {
        let m = row(&summary["methods"]["rows"], pair);
        let order = timestep_integrators::by_name(pair).unwrap().info().order;
        assert_eq!(m["order"].as_u64(), Some(order as u64), "{m}");
        assert!(m["step_seconds"].as_f64().unwrap() > 0.0, "{m}");
        let i = row(&summary["stability"]["intercepts"], pair);
        let method = timestep_integrators::by_name(pair).unwrap();
        let exact = timestep_stability::intercepts(method.as_ref()).unwrap();
        assert_eq!(i["real_limit"].as_f64(), exact.real_limit.value(), "{i}");
        assert!(page.contains(&format!("<td>{pair}</td>")));
    }
    let dopri5 = row(&summary["stability"]["intercepts"], "dopri5");
    let real = dopri5["real_limit"].as_f64().unwrap();
    assert!((-3.4..-3.2).contains(&real), "{real}");
}

/// A sweep the budget cut short ends with a run over the budget before its last point (fewer
/// points than a full sweep), and the note beside its chart names it.
fn cut_short_sweeps_are_named(summary: &serde_json::Value, page: &str) {
    for wp in summary["work_precision"].as_array().unwrap() {
        let budget = wp["run_budget_seconds"].as_f64().unwrap();
        let cut: Vec<&str> = wp["stopped_early"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m.as_str().unwrap())
            .collect();
        let chart = wp["chart"].as_str().unwrap();
        let after = &page[page.find(chart).unwrap()..];
        let note = &after[after.find("<p class=\"cut\">").unwrap()..];
        let note = &note[..note.find("</p>").unwrap()];
        let points = wp["points"].as_array().unwrap();
        let of = |m: &str| {
            points
                .iter()
                .filter(|q| q["method"] == m)
                .collect::<Vec<_>>()
        };
        let full = points
            .iter()
            .map(|p| of(p["method"].as_str().unwrap()).len())
            .max()
            .unwrap();
        for p in points {
            let method = p["method"].as_str().unwrap();
            let runs = of(method);
            let over = runs.last().unwrap()["seconds"].as_f64().unwrap() > budget;
            let cut_here = over && runs.len() < full;
            assert_eq!(
                cut.contains(&method),
                cut_here,
                "{method} on {chart}: {runs:?}"
            );
        }
        for m in &cut {
            assert!(note.contains(m), "{m} not in the note of {chart}: {note}");
        }
        assert_eq!(
            cut.is_empty(),
            note.contains("No sweep was cut short"),
            "{note}"
        );
    }
}

/// Every `docs/NAME.md` on the page is a link to that file, which exists.
fn doc_references_are_links(dir: &Path, page: &str) {
    let mut rest = page.to_string();
    let mut links = 0;
    while let Some(start) = rest.find("<a href=\"") {
        let tail = &rest[start + 9..];
        let href = &tail[..tail.find('"').unwrap()];
        let text_start = start + 9 + href.len() + 2;
        let end = text_start + rest[text_start..].find("</a>").unwrap();
        let text = rest[text_start..end].to_string();
        if let Some(name) = text.strip_prefix("docs/") {
            assert!(href.ends_with(name), "{href} for {text}");
            assert!(dir.join(href).is_file(), "{text} links to missing {href}");
            links += 1;
        }
        rest.replace_range(start..end + 4, "");
    }
    assert!(links >= 5, "{links} doc links");
    assert!(!rest.contains("docs/"), "an unlinked doc reference: {}", {
        let i = rest.find("docs/").unwrap();
        &rest[i.saturating_sub(40)..(i + 40).min(rest.len())]
    });
}

/// The summary keeps full f64 precision (only the page rounds): RK4's real-axis intercept in
/// summary.json is the exact f64 `timestep_stability::intercepts` computes.
fn full_precision(summary: &serde_json::Value) {
    let rk4 = timestep_integrators::by_name("rk4").unwrap();
    let exact = timestep_stability::intercepts(rk4.as_ref())
        .unwrap()
        .real_limit
        .value()
        .unwrap();
    let row = summary["stability"]["intercepts"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["method"] == "rk4")
        .unwrap();
    let written = row["real_limit"].to_string().parse::<f64>().unwrap();
    assert_eq!(written.to_bits(), exact.to_bits(), "{written} != {exact}");
    assert!((exact + 2.785293563).abs() < 1e-9, "{exact}");
}

#[test]
fn unwritable_out_is_an_error_before_any_work() {
    let dir = temp_dir("report-unwritable");
    let file = dir.join("a-file");
    std::fs::write(&file, "x").unwrap();
    // The refusal is the --out check's own message, which `report` gives before building
    // anything; an error from the work would say "building the report". No wall-time
    // assertion: tests never time (docs/advice.md).
    let err = timestep(&["report", "--quick", "--out", file.to_str().unwrap()]).fails_with(&[
        "--out",
        "a-file",
        "not a directory",
    ]);
    assert!(!err.contains("building the report"), "{err}");
    let err = timestep(&["report", "--quick", "--out", "/proc/nonexistent/report"])
        .fails_with(&["--out /proc/nonexistent/report", "cannot create"]);
    assert!(!err.contains("building the report"), "{err}");
}
