//! What the quick report's page says (issue 29): the hidden-curve notes of the ledger charts,
//! the sections that leave out the pairs, round-off energies, one number format per table, and
//! the replay's titles and commands. One quick report is built and shared by every test.
use std::path::PathBuf;
use std::sync::OnceLock;
use timestep_report::{build_report, Plan, ReportOptions};

/// The quick report's directory, built once.
fn report() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("report-page");
        let mut options = ReportOptions::new(&dir, true);
        options.progress = false;
        build_report(&options).expect("the quick report builds");
        dir
    })
}

fn read(name: &str) -> String {
    std::fs::read_to_string(report().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The page's section `id`, from its opening tag to its end.
fn section(id: &str) -> String {
    let page = read("index.html");
    let start = page
        .find(&format!("<section id=\"{id}\""))
        .unwrap_or_else(|| panic!("no section {id}"));
    let end = page[start..].find("</section>").expect("section ends") + start;
    page[start..end].to_string()
}

/// The texts of an SVG's `<text>` elements, in document order, trimmed.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..t.find("</text>")?];
            Some(body.trim().replace("&amp;", "&"))
        })
        .collect()
}

/// The legend entry of `method` (its name, possibly with "(diverged at step k)") and the text
/// after it (its note, if it has one).
fn entry_and_next(texts: &[String], method: &str) -> (String, String) {
    let k = texts
        .iter()
        .position(|t| t == method || t.starts_with(&format!("{method} (")))
        .unwrap_or_else(|| panic!("no legend entry for {method} in {texts:?}"));
    (
        texts[k].clone(),
        texts.get(k + 1).cloned().unwrap_or_default(),
    )
}

/// `hidden` is drawn under `top`: its entry's note names the entry of `top`, and `top` has none.
fn assert_hidden_under(chart: &str, hidden: &str, top: &str) {
    let texts = svg_texts(&read(chart));
    let (_, note) = entry_and_next(&texts, hidden);
    let (top_entry, top_note) = entry_and_next(&texts, top);
    assert_eq!(
        note,
        format!("hidden under {top_entry}"),
        "{chart}: {hidden}'s legend entry"
    );
    assert!(!top_note.starts_with("hidden under"), "{chart}: {top_note}");
}

#[test]
fn the_ledger_charts_say_which_curve_hides_which() {
    let plan = Plan::quick();
    let summary: serde_json::Value = serde_json::from_str(&read("summary.json")).unwrap();
    // On the chain, heun and midpoint leave the window at the same step (both diverge there):
    // drawn, heun's line is midpoint's.
    let chain = &summary["ledger"][0];
    assert_eq!(chain["scene"], plan.chain);
    let diverged = |m: &str| {
        chain["rows"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["method"] == m)
            .map(|r| r["diverged_step"].clone())
    };
    assert!(diverged("heun").unwrap().is_u64());
    assert_eq!(diverged("heun"), diverged("midpoint"));
    for part in ["physical", "numerical"] {
        let chart = format!("ledger-{part}-{}.svg", plan.chain);
        assert_hidden_under(&chart, "heun", "midpoint");
    }
    // On the cloth, projective dynamics solves backward Euler's step: one line.
    let chart = format!("ledger-numerical-{}.svg", plan.cloth);
    assert_hidden_under(&chart, "backward-euler", "projective-dynamics");
}

/// The first sentence of a section's first paragraph.
fn first_sentence(id: &str) -> String {
    let html = section(id);
    let p = &html[html.find("<p>").expect("a paragraph") + 3..];
    p[..p.find(". ").or_else(|| p.find("</p>")).unwrap() + 1].to_string()
}

#[test]
fn sections_without_the_pairs_say_so_first() {
    let fixed = timestep_integrators::registry().len();
    let pairs = timestep_integrators::pair_names();
    assert!(fixed > 0 && !pairs.is_empty());
    for id in ["energy", "failures", "ledger"] {
        let first = first_sentence(id);
        assert!(
            first.starts_with(&format!("The {fixed} fixed-step methods; the pairs")),
            "{id}: {first}"
        );
        assert!(first.contains("choose their own steps"), "{id}: {first}");
        for p in &pairs {
            assert!(first.contains(p), "{id}: {first} does not name {p}");
        }
    }
}

/// The `<table>`s of an HTML text, each as (caption, body text without `<code>` cells).
fn tables(html: &str) -> Vec<(String, String)> {
    let between = |s: &str, open: &str, close: &str| -> Option<String> {
        let a = s.find(open)? + open.len();
        Some(s[a..a + s[a..].find(close)?].to_string())
    };
    html.split("<table>")
        .skip(1)
        .map(|t| {
            let t = &t[..t.find("</table>").expect("table ends")];
            let caption = between(t, "<caption>", "</caption>").unwrap_or_default();
            let mut body = between(t, "<tbody>", "</tbody>").expect("a body");
            while let Some(a) = body.find("<code>") {
                let b = body[a..].find("</code>").expect("code ends") + a;
                body.replace_range(a..b + 7, " ");
            }
            (caption, body)
        })
        .collect()
}

/// The numbers of a text: tokens of digits, `.`, `e` and a leading `-` that stand alone (not
/// inside a name such as `rk4` or `cloth-6`).
fn numbers(text: &str) -> Vec<String> {
    let chars: Vec<char> = text.chars().collect();
    let glued = |c: char| c.is_alphanumeric() || c == '_' || c == '.' || c == '-';
    let mut out = Vec::new();
    let mut k = 0;
    while k < chars.len() {
        let start_ok = k == 0 || !glued(chars[k - 1]);
        let digit_at = |i: usize| chars.get(i).is_some_and(char::is_ascii_digit);
        let begins = digit_at(k) || (chars[k] == '-' && digit_at(k + 1));
        if !(start_ok && begins) {
            k += 1;
            continue;
        }
        let mut end = k + 1;
        while end < chars.len()
            && (chars[end].is_ascii_digit()
                || chars[end] == '.'
                || (chars[end] == 'e' && (digit_at(end + 1) || chars.get(end + 1) == Some(&'-')))
                || (chars[end] == '-' && chars[end - 1] == 'e'))
        {
            end += 1;
        }
        if end == chars.len() || !chars[end].is_alphanumeric() {
            out.push(chars[k..end].iter().collect());
        }
        k = end;
    }
    out
}

#[test]
fn every_table_uses_one_number_format() {
    let page = read("index.html");
    let all = tables(&page);
    assert!(all.len() >= 10, "{} tables", all.len());
    for (caption, body) in &all {
        let tokens = numbers(body);
        let scientific: Vec<&String> = tokens.iter().filter(|t| t.contains('e')).collect();
        let plain: Vec<&String> = tokens
            .iter()
            .filter(|t| t.contains('.') && !t.contains('e'))
            .collect();
        assert!(
            scientific.is_empty() || plain.is_empty(),
            "a table ({caption}) mixes {:?} with {:?}",
            &scientific[..scientific.len().min(3)],
            &plain[..plain.len().min(3)]
        );
        // Scientific only where plain would not do: magnitudes over 1e3 apart or out of
        // plain range.
        if !scientific.is_empty() {
            let mags: Vec<f64> = tokens
                .iter()
                .map(|t| t.parse::<f64>().unwrap().abs())
                .filter(|a| *a > 0.0)
                .collect();
            let (lo, hi) = mags
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(l, h), a| (l.min(*a), h.max(*a)));
            assert!(
                hi > 1e3 * lo || lo < 1e-3 || hi >= 1e4,
                "a scientific table ({caption}) of numbers from {lo} to {hi}"
            );
        }
    }
}

#[test]
fn energies_within_round_off_of_zero_print_as_zero_and_say_the_bound() {
    let plan = Plan::quick();
    for (id, scenes) in [
        ("energy", vec!["oscillator", "pendulum"]),
        ("failures", vec![plan.cloth]),
        ("ledger", vec![plan.chain, plan.cloth]),
    ] {
        let found = tables(&section(id));
        assert_eq!(found.len(), scenes.len(), "{id}");
        for ((caption, body), name) in found.iter().zip(scenes) {
            let scale = timestep_scenes::builtin(name).unwrap().energy_scale();
            let bound: f64 = caption
                .split_once("within ")
                .and_then(|(_, rest)| rest.split_once(" J of zero print as 0"))
                .unwrap_or_else(|| panic!("{id}, {name}: caption {caption:?} states no bound"))
                .0
                .parse()
                .unwrap();
            // Round-off of the scene's energies: a few epsilons of its scale, far below it.
            assert!(
                bound >= f64::EPSILON * scale && bound <= 1e-12 * scale,
                "{id}, {name}: {bound} J against a scale of {scale} J"
            );
            assert_eq!(caption.matches(" J of zero").count(), 1, "{caption}");
            for t in numbers(body) {
                let x: f64 = t.parse().unwrap();
                assert!(
                    x == 0.0 || x.abs() > bound,
                    "{id}, {name}: {t} J is round-off"
                );
            }
        }
    }
}

#[test]
fn the_replay_names_each_panel_above_it_and_gives_both_commands() {
    let plan = Plan::quick();
    let html = section("replay");
    let summary: serde_json::Value = serde_json::from_str(&read("summary.json")).unwrap();
    let scenes = summary["replay"]["scenes"].as_array().unwrap();
    assert_eq!(scenes.len(), 2);
    let dt = format!("--dt {:?}", plan.frame_dt);
    let panels: Vec<&str> = html
        .split("<figure class=\"replay-panel\"")
        .skip(1)
        .collect();
    assert_eq!(panels.len(), 4);
    let mut rest = html.as_str();
    for (k, s) in scenes.iter().enumerate() {
        let scene = s["scene"].as_str().unwrap();
        for (r, m) in s["methods"].as_array().unwrap().iter().enumerate() {
            let m = m.as_str().unwrap();
            // Above the canvas: the method, its kind and order (from the registry), the step.
            let panel = panels[2 * k + r];
            let above = &panel[..panel.find("<canvas").expect("a canvas")];
            let info = timestep_integrators::by_name(m).unwrap().info();
            for want in [
                format!("<b>{m}</b>"),
                format!("{}, order {}", info.kind.as_str(), info.order),
                "dt = 1/60 s".to_string(),
            ] {
                assert!(above.contains(&want), "{scene}, panel {r}: {above}");
            }
        }
        // After the scene's panels: one Reproduce line with each panel's run and the report.
        let at = rest
            .find("<p class=\"cmd\">Reproduce:")
            .expect("a Reproduce line");
        let line = &rest[at..at + rest[at..].find("</p>").unwrap()];
        for m in s["methods"].as_array().unwrap() {
            let run = format!(
                "timestep run --scene {scene} --method {} {dt} --out ",
                m.as_str().unwrap()
            );
            assert!(line.contains(&run), "{line} lacks {run}");
        }
        assert!(
            line.contains(&format!("timestep report{} --out", plan.flag())),
            "{line}"
        );
        rest = &rest[at + 1..];
    }
}
