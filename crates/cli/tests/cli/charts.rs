//! Every chart the CLI and the report draw, read back as a person would: no two texts overlap
//! (boxes of font size x characters), and every series drawn in a plot has a legend entry of
//! its colour (issue 29).
use crate::util::*;
use std::path::{Path, PathBuf};

/// A text of a chart and its box `[x0, y0, x1, y1]`: 0.6 em per character (above the mean
/// advance of sans-serif digits and lower case), one em tall, placed by plotters' anchor
/// (`text-anchor`) and vertical position (`dy`), turned by its `rotate(270)`.
fn text_boxes(doc: &roxmltree::Document) -> Vec<(String, [f64; 4])> {
    let mut out: Vec<(String, [f64; 4])> = Vec::new();
    for t in doc.descendants().filter(|n| n.has_tag_name("text")) {
        let label = t.text().unwrap_or("").trim().to_string();
        if label.is_empty() {
            continue;
        }
        let num = |k: &str| t.attribute(k).and_then(|v| v.parse::<f64>().ok());
        let (x, y, size) = (
            num("x").unwrap(),
            num("y").unwrap(),
            num("font-size").unwrap(),
        );
        let w = 0.6 * size * label.chars().count() as f64;
        let (u0, u1) = match t.attribute("text-anchor") {
            Some("middle") => (-w / 2.0, w / 2.0),
            Some("end") => (-w, 0.0),
            _ => (0.0, w),
        };
        let (v0, v1) = match t.attribute("dy") {
            Some("0.76em") => (0.0, size),
            Some("0.5ex") => (-size / 2.0, size / 2.0),
            Some("-0.5ex") => (-size, 0.0),
            _ => (-0.8 * size, 0.2 * size),
        };
        let turned = t
            .attribute("transform")
            .is_some_and(|r| r.starts_with("rotate(270"));
        let b = if turned {
            [x + v0, y - u1, x + v1, y - u0]
        } else {
            [x + u0, y + v0, x + u1, y + v1]
        };
        // plotters writes some tick labels twice at one place: one text.
        if !out.iter().any(|(l, o)| *l == label && o == &b) {
            out.push((label, b));
        }
    }
    out
}

/// The pairs of texts of `svg` whose boxes overlap by more than a pixel both ways.
pub fn overlapping_texts(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    let boxes = text_boxes(&doc);
    let mut out = Vec::new();
    for (i, (a, p)) in boxes.iter().enumerate() {
        for (b, q) in &boxes[..i] {
            let (dx, dy) = (
                p[2].min(q[2]) - p[0].max(q[0]),
                p[3].min(q[3]) - p[1].max(q[1]),
            );
            if dx > 1.0 && dy > 1.0 {
                out.push(format!("{b:?} and {a:?}"));
            }
        }
    }
    out
}

/// The first point of a drawn element (`points`, or a circle's centre).
fn first_point(n: &roxmltree::Node) -> Option<(f64, f64)> {
    if n.has_tag_name("circle") {
        return Some((
            n.attribute("cx")?.parse().ok()?,
            n.attribute("cy")?.parse().ok()?,
        ));
    }
    let first = n.attribute("points")?.split_whitespace().next()?;
    let (x, y) = first.split_once(',')?;
    Some((x.parse().ok()?, y.parse().ok()?))
}

/// The colours of data drawn in `svg`'s plot areas that no legend sample has (axes, grid and
/// greys aside; charts without a legend list nothing).
pub fn series_without_legend(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    let rect = |class: &str| -> Vec<[f64; 4]> {
        doc.descendants()
            .filter(|n| n.has_tag_name("rect") && n.attribute("class") == Some(class))
            .map(|n| {
                let a = |k: &str| n.attribute(k).unwrap().parse::<f64>().unwrap();
                [a("x"), a("y"), a("x") + a("width"), a("y") + a("height")]
            })
            .collect()
    };
    let (plots, legends) = (rect("plot-area"), rect("legend"));
    let inside =
        |b: &[f64; 4], (x, y): (f64, f64)| x >= b[0] && x <= b[2] && y >= b[1] && y <= b[3];
    let neutral = ["#000000", "#FFFFFF", "#A0A0A0"];
    let colours = |boxes: &[[f64; 4]]| -> Vec<String> {
        let mut c: Vec<String> = doc
            .descendants()
            .filter(|n| {
                ["polyline", "polygon", "circle"]
                    .iter()
                    .any(|t| n.has_tag_name(*t))
            })
            .filter(|n| first_point(n).is_some_and(|p| boxes.iter().any(|b| inside(b, p))))
            .filter_map(|n| {
                n.attribute("stroke")
                    .or(n.attribute("fill"))
                    .map(str::to_uppercase)
            })
            .filter(|c| !neutral.contains(&c.as_str()))
            .collect();
        c.sort();
        c.dedup();
        c
    };
    if legends.is_empty() {
        return Vec::new();
    }
    let listed = colours(&legends);
    colours(&plots)
        .into_iter()
        .filter(|c| !listed.contains(c))
        .collect()
}

fn svgs_in(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .collect();
    v.sort();
    v
}

/// Every text of every chart in `files` clear of the others; every series in the legend.
pub fn charts_read_cleanly(files: &[PathBuf]) {
    let mut bad = Vec::new();
    for f in files {
        let svg = std::fs::read_to_string(f).unwrap();
        for o in overlapping_texts(&svg) {
            bad.push(format!("{}: texts overlap: {o}", f.display()));
        }
        for c in series_without_legend(&svg) {
            bad.push(format!(
                "{}: a series in {c} has no legend entry",
                f.display()
            ));
        }
    }
    assert!(
        bad.is_empty(),
        "{} problems:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

#[test]
fn the_cli_charts_committed_and_redrawn_read_cleanly() {
    let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs");
    let mut files = svgs_in(&docs.join("stability"));
    let dir = temp_dir("charts-read");
    for entry in std::fs::read_dir(docs.join("work-precision")).unwrap() {
        let committed = entry.unwrap().path();
        if !committed.join("points.json").exists() {
            continue;
        }
        files.extend(svgs_in(&committed));
        // Redrawn from its points.json, as `timestep work-precision` draws it.
        let out = dir.join(committed.file_name().unwrap());
        std::fs::create_dir_all(&out).unwrap();
        let json = std::fs::read_to_string(committed.join("points.json")).unwrap();
        let points = timestep_precision::PointsFile::from_json(&json).unwrap();
        timestep_precision::write_outputs_from(&points, &out).unwrap();
        files.extend(svgs_in(&out));
    }
    let stability = dir.join("stability");
    timestep(&["stability", "--out", stability.to_str().unwrap()]);
    files.extend(svgs_in(&stability));
    assert!(files.len() > 40, "{} charts", files.len());
    charts_read_cleanly(&files);
}
