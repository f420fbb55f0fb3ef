//! Issue 28, items 4-7: work bounds that count iterations, `--out` refused before the work
//! and nothing left behind, numbers a person reads, one convention for every flag.
use crate::util::{temp_dir, timestep, timestep_in, timestep_within, Run};
use std::collections::BTreeSet;
use std::path::Path;
use std::time::Duration;

/// A refusal comes before any work: well within this.
const LIMIT: Duration = Duration::from_secs(10);

/// Longest number any text output may hold (issue 28 item 6).
const LONGEST_NUMBER: usize = 25;

/// Every file and directory under `dir`, relative, sorted.
fn listing(dir: &Path) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            seen.insert(path.strip_prefix(dir).unwrap().display().to_string());
            if path.is_dir() {
                stack.push(path);
            }
        }
    }
    seen
}

/// The longest run of number characters (digits, `.`, `e`, `E`, `+`, `-`) that starts with
/// a digit, in `text`.
fn longest_number(text: &str) -> String {
    let mut best = String::new();
    let mut current = String::new();
    for c in text.chars() {
        let number_char = c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-');
        if number_char && (!current.is_empty() || c.is_ascii_digit()) {
            current.push(c);
        } else {
            current.clear();
        }
        if current.len() > best.len() {
            best = current.clone();
        }
    }
    best
}

fn assert_short_numbers(what: &str, text: &str) {
    let n = longest_number(text);
    assert!(
        n.len() <= LONGEST_NUMBER,
        "{what} holds a number of {} characters: {n}",
        n.len()
    );
}

#[test]
fn iterations_enter_the_run_bound_and_the_refusal_names_the_product() {
    for iterations in ["100000000", "1e8"] {
        let run = timestep_within(
            LIMIT,
            &[
                "run",
                "--scene",
                "cloth-8",
                "--method",
                "xpbd",
                "--dt",
                "1e-3",
                "--iterations",
                iterations,
            ],
        );
        run.fails_with(&[
            "error: the run needs 1000 steps x 100000000 iterations per step = 100000000000 step-iterations (dt = 0.001 s to t_end = 1 s), more than --max-steps 1000000000; lower --iterations, use a larger --dt or raise --max-steps\n",
        ]);
    }
    // Projective dynamics' default 10 iterations count too: 2e8 steps alone fit 1e9, not x 10.
    timestep_within(
        LIMIT,
        &[
            "run",
            "--scene",
            "cloth-8",
            "--method",
            "projective-dynamics",
            "--dt",
            "5e-9",
        ],
    )
    .fails_with(&[
        "200000000 steps x 10 iterations per step",
        "--max-steps 1000000000",
    ]);
}

#[test]
fn an_unwritable_out_is_refused_before_the_first_step_and_the_folder_stays_as_it_was() {
    let dir = temp_dir("issue-028-out");
    std::fs::create_dir(dir.join("some-dir.csv")).unwrap();
    std::fs::create_dir(dir.join("cache.obj")).unwrap();
    std::fs::write(dir.join("keep.txt"), "an earlier file\n").unwrap();
    let before = listing(&dir);
    let cases: [(&str, &str); 4] = [
        ("some-dir.csv", "--out some-dir.csv: is a directory"),
        (
            "missing/x.csv",
            "--out missing/x.csv: the directory missing does not exist",
        ),
        (
            "missing/x.pc2",
            "--out missing/x.pc2: the directory missing does not exist",
        ),
        // The PC2's OBJ of the first frame would go to a directory.
        (
            "cache.pc2",
            "--out cache.pc2: the OBJ of the first frame goes to cache.obj, which is a directory",
        ),
    ];
    for (out, message) in cases {
        // 1e6 steps of cloth-8: the refusal must come before them (within the time limit).
        let run = timestep_in(
            &dir,
            &[
                "run",
                "--scene",
                "cloth-8",
                "--method",
                "symplectic-euler",
                "--dt",
                "1e-6",
                "--out",
                out,
            ],
        );
        run.fails_with(&[message]);
        assert_eq!(listing(&dir), before, "--out {out} changed the folder");
    }
}

/// Every text a run prints or writes (summary, note, OBJ frames, the PC2's OBJ, CSV).
fn run_texts(
    dir: &Path,
    scene: &str,
    method: &str,
    dt: &str,
    t_end: &str,
) -> Vec<(String, String)> {
    let mut texts = Vec::new();
    for out in ["frames/f.obj", "cache.pc2", "traj.csv"] {
        let run = timestep_in(
            dir,
            &[
                "run", "--scene", scene, "--method", method, "--dt", dt, "--t-end", t_end,
                "--every", "40", "--out", out,
            ],
        );
        texts.push((format!("{method} --out {out}: stdout"), run.stdout()));
        texts.push((format!("{method} --out {out}: stderr"), run.stderr()));
    }
    let mut files: Vec<_> = listing(dir).into_iter().collect();
    files.retain(|f| f.ends_with(".obj") || f.ends_with(".csv"));
    for f in files {
        texts.push((f.clone(), std::fs::read_to_string(dir.join(&f)).unwrap()));
    }
    texts
}

#[test]
fn no_text_output_holds_a_number_longer_than_25_characters() {
    // cloth-8 with forward Euler at 1 ms diverges to energies of 1e306 J and coordinates
    // of 1e150 m; backward Euler at 10 ms is a normal run.
    let diverged = temp_dir("issue-028-numbers-diverged");
    let texts = run_texts(&diverged, "cloth-8", "forward-euler", "0.001", "0.44");
    let summary = &texts[0].1;
    assert!(summary.contains("DIVERGED"), "{summary}");
    let normal = temp_dir("issue-028-numbers-normal");
    let mut all = texts;
    all.extend(run_texts(
        &normal,
        "cloth-8",
        "backward-euler",
        "0.01",
        "0.5",
    ));
    for args in [
        vec!["methods"],
        vec!["stability", "--method", "rk4"],
        vec!["dt-limit", "--scene", "oscillator", "--method", "rk4"],
        vec!["convergence", "--scene", "oscillator", "--method", "rk4"],
        vec!["advise", "--scene", "cloth-6", "--budget-ms", "1"],
    ] {
        let run = timestep(&args);
        all.push((args.join(" "), run.ok()));
    }
    for (what, text) in &all {
        assert_short_numbers(what, text);
    }
    // The diverged frames really hold the huge values, in scientific notation.
    let last_csv = std::fs::read_to_string(diverged.join("traj.csv")).unwrap();
    assert!(
        last_csv.contains("e1") || last_csv.contains("e2"),
        "{last_csv}"
    );
}

#[test]
fn count_flags_take_one_form_and_one_message() {
    let xpbd = |flag: &str, value: &str| -> Run {
        timestep(&[
            "run", "--scene", "cloth-8", "--method", "xpbd", "--dt", "0.01", "--t-end", "0.02",
            flag, value,
        ])
    };
    for (flag, value) in [
        ("--iterations", "-3"),
        ("--iterations", "0"),
        ("--iterations", "1.5"),
        ("--max-steps", "-3"),
        ("--max-steps", "1.5"),
        ("--every", "-2"),
    ] {
        xpbd(flag, value).fails_with(&[&format!(
            "error: {flag} must be a whole number >= 1, got {value}\n"
        )]);
    }
    timestep(&[
        "run",
        "--scene",
        "cloth-8",
        "--method",
        "backward-euler",
        "--dt",
        "0.01",
        "--threads",
        "0",
    ])
    .fails_with(&["error: --threads must be a whole number >= 1, got 0\n"]);
    // 1e1 is 10 wherever a count is taken: the same bits as 10.
    let ten = xpbd("--iterations", "10").ok();
    let e1 = xpbd("--iterations", "1e1").ok();
    let strip = |t: &str| crate::determinism::strip_wall_clock(t);
    assert_eq!(strip(&ten), strip(&e1));
    assert!(ten.contains("options: iterations 10"), "{ten}");
}

#[test]
fn scene_names_ignore_case_and_near_misses_get_did_you_mean() {
    let args = |scene: &str| {
        vec![
            "run".to_string(),
            "--scene".into(),
            scene.into(),
            "--method".into(),
            "rk4".into(),
            "--dt".into(),
            "0.001".into(),
            "--t-end".into(),
            "0.01".into(),
            "--json".into(),
        ]
    };
    let run = |scene: &str| {
        let a = args(scene);
        timestep(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let mut lower = run("cloth-8").json();
    let mut upper = run("Cloth-8").json();
    for j in [&mut lower, &mut upper] {
        j.as_object_mut().unwrap().remove("seconds");
    }
    assert_eq!(lower, upper);
    run("clth-16").fails_with(&[
        "error: --scene clth-16: unknown scene `clth-16`: valid scenes are",
        "; did you mean cloth-16?\n",
    ]);
    run("pendulm").fails_with(&["; did you mean pendulum?\n"]);
}

#[test]
fn the_summary_prints_every_method_option_the_json_gives() {
    for method in ["xpbd", "projective-dynamics", "backward-euler", "bdf2"] {
        let args = [
            "run", "--scene", "cloth-8", "--method", method, "--dt", "0.01", "--t-end", "0.03",
        ];
        let text = timestep(&args).ok();
        let mut json_args = args.to_vec();
        json_args.push("--json");
        let json = timestep(&json_args).json();
        let line = text
            .lines()
            .find(|l| l.starts_with("options: "))
            .unwrap_or_else(|| panic!("no options line\n{text}"));
        let mut shown = 0;
        for key in [
            "tangent",
            "linear_solver",
            "threads",
            "iterations",
            "accelerate",
        ] {
            let value = match &json[key] {
                serde_json::Value::Null => continue,
                serde_json::Value::String(s) => s.clone(),
                v => v.to_string(),
            };
            let pair = format!("{} {value}", key.replace('_', "-"));
            assert!(line.contains(&pair), "{method}: {line} lacks {pair}");
            shown += 1;
        }
        assert!(shown > 0, "{method}: no option in the JSON");
    }
}

#[test]
fn a_diverged_run_names_the_predicted_stable_dt_and_the_command_that_measures_it() {
    let run = timestep(&[
        "run",
        "--scene",
        "cloth-8",
        "--method",
        "forward-euler",
        "--dt",
        "0.001",
    ]);
    run.exits_diverged();
    let note = run.stderr();
    assert!(
        note.contains("`timestep dt-limit --scene cloth-8 --method forward-euler` measures it"),
        "{note}"
    );
    let marker = "forward-euler is predicted stable below dt = ";
    let at = note.find(marker).unwrap_or_else(|| panic!("{note}")) + marker.len();
    let predicted: f64 = note[at..].split(' ').next().unwrap().parse().unwrap();
    // It diverged at 1 ms, so the prediction is below that, and it is the one dt-limit gives.
    assert!(predicted < 0.001, "{note}");
    let limits = timestep(&[
        "dt-limit",
        "--scene",
        "cloth-8",
        "--method",
        "forward-euler",
        "--json",
    ])
    .json();
    let exact = limits[0]["dt_predicted"].as_f64().unwrap();
    assert!(
        (predicted - exact).abs() <= 5e-4 * exact,
        "{predicted} against {exact}"
    );
}

#[test]
fn methods_says_backward_euler_uses_modified_newton_and_its_run_does() {
    let table = timestep(&["methods"]).ok();
    let row = table
        .lines()
        .find(|l| l.starts_with("backward-euler "))
        .unwrap();
    assert!(
        row.contains("modified Newton") && !row.starts_with("full Newton"),
        "{row}"
    );
    // Modified Newton: fewer factorizations than Newton iterations (one per step, reused).
    let j = timestep(&[
        "run",
        "--scene",
        "cloth-8",
        "--method",
        "backward-euler",
        "--dt",
        "0.01",
        "--t-end",
        "0.2",
        "--json",
    ])
    .json();
    assert_eq!(j["linear_solver"], "direct");
    let (f, n) = (
        j["factorizations"].as_u64().unwrap(),
        j["newton_iterations"].as_u64().unwrap(),
    );
    assert!(f < n, "{f} factorizations, {n} Newton iterations");
}

#[test]
fn stability_covers_the_pairs_or_says_why_not() {
    let text = timestep(&["stability"]).ok();
    for pair in ["bs3", "dopri5", "tsit5"] {
        let in_table = text.contains(&format!("| {pair} |"));
        let explained = text
            .lines()
            .any(|l| l.contains(pair) && l.contains("left out") && l.contains("error control"));
        assert!(
            in_table || explained,
            "{pair} neither in the table nor explained\n{text}"
        );
    }
}
