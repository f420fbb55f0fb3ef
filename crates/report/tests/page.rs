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
