use proptest::prelude::*;
use timestep_scenes::{from_toml_str, SceneError};

const LABEL: &str = "fuzz.toml";

/// A scene file using every key of the explicit form.
const EXPLICIT: &str = r#"name = "fuzz"
t_end = 1.0
dt = 0.01
gravity = [0.0, -9.81, 0.0]
known_answer = "oscillator"
[[particles]]
position = [0.0, 0.0, 0.0]
pinned = true
[[particles]]
position = [1.0, 0.0, 0.0]
velocity = [0.0, 0.5, 0.0]
mass = 1.0
[[particles]]
position = [1.0, 1.0, 0.0]
mass = 2.0
[[springs]]
particles = [0, 1]
k = 100.0
rest_length = 1.0
damping = 0.5
[[springs]]
particles = [1, 2]
k = 10.0
[[forces]]
kind = "drag"
c = 0.1
"#;

/// A generator file (mutations never insert digits here, so n stays small).
const GENERATOR: &str = "name = \"g\"\ndt = 0.01\n[generator]\nkind = \"cloth\"\nn = 4\nk = 50.0\nc = 0.5\nt_end = 1.0\ngravity = [0.0, -9.81, 0.0]\n";

/// Pieces of TOML to splice in.
const TOKENS: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-",
    "=",
    "\"",
    "'",
    "[",
    "]",
    "[[",
    "]]",
    "{",
    "}",
    ",",
    ".",
    "\n",
    " ",
    "#",
    "true",
    "false",
    "pinned",
    "mass",
    "k",
    "kind",
    "\"wind\"",
    "\"gravity\"",
    "e9",
    "1e308",
    "0",
    "1",
    "7",
    "-1",
    "18446744073709551616",
    "particles",
    "[[springs]]\n",
    "[[forces]]\n",
    "[generator]\n",
    "\u{e9}",
    "\\u0000",
    "\"\"\"",
    "1979-05-27",
];

fn check(text: &str) -> Result<(), TestCaseError> {
    match from_toml_str(text, LABEL) {
        Ok(scene) => {
            // A scene that loads is usable.
            prop_assert!(scene.t_end.is_finite() && scene.t_end > 0.0);
            prop_assert!(scene.system.validate_state(&scene.initial).is_ok());
            prop_assert!(scene.system.particles().free_count() > 0);
            prop_assert!(scene.energy_scale().is_finite());
        }
        Err(SceneError::Model(e)) => {
            prop_assert!(!e.to_string().is_empty());
        }
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(
                msg.contains(LABEL),
                "message does not name the file: {}",
                msg
            );
        }
    }
    Ok(())
}

/// Apply edits: (position fraction, delete count, token index).
fn mutate(base: &str, edits: &[(f64, usize, usize)], digits: bool) -> String {
    let mut chars: Vec<char> = base.chars().collect();
    for &(at, delete, token) in edits {
        let pos = ((at * chars.len() as f64) as usize).min(chars.len());
        let end = (pos + delete).min(chars.len());
        chars.drain(pos..end);
        let mut tok = TOKENS[token % TOKENS.len()];
        if !digits && tok.chars().any(|c| c.is_ascii_digit()) {
            tok = "x";
        }
        for (k, c) in tok.chars().enumerate() {
            chars.insert(pos + k, c);
        }
    }
    chars.into_iter().collect()
}

fn edits() -> impl Strategy<Value = Vec<(f64, usize, usize)>> {
    prop::collection::vec((0.0..1.0f64, 0usize..6, 0usize..64), 1..5)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_text_never_panics(text in "\\PC{0,200}") {
        check(&text)?;
    }

    #[test]
    fn mutated_scene_files_never_panic(e in edits()) {
        check(&mutate(EXPLICIT, &e, true))?;
    }

    #[test]
    fn mutated_generator_files_never_panic(e in edits()) {
        check(&mutate(GENERATOR, &e, false))?;
    }

    #[test]
    fn random_lines_of_keys_never_panic(lines in prop::collection::vec(
        (prop::sample::select(vec!["t_end", "dt", "gravity", "mass", "position", "n", "kind", "particles", "k"]),
         prop::sample::select(vec!["1.0", "-1", "nan", "[0, 0, 0]", "\"chain\"", "[[particles]]", "[1, 0]", "true", "0"])),
        0..12)) {
        let text: String = lines.iter().map(|(k, v)| format!("{k} = {v}\n")).collect();
        check(&text)?;
    }
}
