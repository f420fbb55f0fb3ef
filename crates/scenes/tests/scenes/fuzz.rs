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
[[faces]]
particles = [0, 1, 2]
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
    "[[faces]]\n",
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
            // Its faces have at least 3 particles, each in range and once.
            let n = scene.particle_count();
            for face in &scene.faces {
                prop_assert!(face.len() >= 3 && face.iter().all(|&i| i < n), "{:?}", face);
                let mut sorted = face.clone();
                sorted.sort_unstable();
                sorted.dedup();
                prop_assert_eq!(sorted.len(), face.len());
            }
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

/// Four particles, p0 pinned, and one `[[faces]]` entry listing `face`.
fn four_particles_with_face(face: &[usize]) -> String {
    let mut text = String::from("t_end = 1.0\n");
    for (i, p) in [
        "[0.0, 0.0, 0.0]",
        "[1.0, 0.0, 0.0]",
        "[1.0, 0.0, 1.0]",
        "[0.0, 0.0, 1.0]",
    ]
    .iter()
    .enumerate()
    {
        let kind = if i == 0 {
            "pinned = true"
        } else {
            "mass = 1.0"
        };
        text += &format!("[[particles]]\nposition = {p}\n{kind}\n");
    }
    let list: Vec<String> = face.iter().map(|i| i.to_string()).collect();
    text + &format!("[[faces]]\nparticles = [{}]\n", list.join(", "))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    /// A face loads exactly when it has at least 3 particles, all in range and distinct, and
    /// then as given; else the error is the one for its first fault.
    #[test]
    fn a_face_loads_exactly_when_it_is_valid(face in prop::collection::vec(0usize..6, 0..7)) {
        let result = from_toml_str(&four_particles_with_face(&face), LABEL);
        let distinct = face.iter().enumerate().all(|(k, i)| !face[..k].contains(i));
        let valid = face.len() >= 3 && face.iter().all(|&i| i < 4) && distinct;
        match result {
            Ok(scene) => {
                prop_assert!(valid, "{:?} loaded", face);
                prop_assert_eq!(scene.faces, vec![face]);
            }
            Err(SceneError::FaceTooSmall { count, .. }) => prop_assert_eq!(count, face.len()),
            Err(SceneError::IndexOutOfRange { index, .. }) => prop_assert!(!valid && index >= 4),
            Err(SceneError::RepeatedFaceParticle { particle, .. }) => {
                prop_assert!(!distinct && face.iter().filter(|&&i| i == particle).count() > 1)
            }
            Err(e) => prop_assert!(false, "{:?}: unexpected {}", face, e),
        }
    }
}
