use crate::util::{assert_same, parse};
use std::path::PathBuf;
use timestep_model::{DampedPair, Spring};
use timestep_scenes::{builtin, from_toml_str, load, load_file, ForceSpec, KnownAnswer};

/// The shipped scene files and the builtin each must equal.
const SHIPPED: &[(&str, &str)] = &[
    ("oscillator.toml", "oscillator"),
    ("damped-oscillator.toml", "damped-oscillator"),
    ("pendulum.toml", "pendulum"),
    ("chain-16.toml", "chain-16"),
    ("cloth-16.toml", "cloth-16"),
    ("cloth-32.toml", "cloth-32"),
    ("cloth-64.toml", "cloth-64"),
];

fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

#[test]
fn shipped_files_equal_the_builtins() {
    for (file, name) in SHIPPED {
        let path = scenes_dir().join(file);
        let from_file = load_file(&path).unwrap_or_else(|e| panic!("{e}"));
        let reference = builtin(name).unwrap();
        assert_same(&from_file, &reference);
        // `load` takes the path as well.
        let again = load(path.to_str().unwrap()).unwrap();
        assert_same(&again, &reference);
    }
}

#[test]
fn every_shipped_file_is_checked() {
    let mut found: Vec<String> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|f| f.ends_with(".toml"))
        .collect();
    found.sort();
    let mut listed: Vec<String> = SHIPPED.iter().map(|(f, _)| f.to_string()).collect();
    listed.sort();
    assert_eq!(found, listed);
}

#[test]
fn explicit_form_builds_forces_in_the_standard_order() {
    let text = r#"
name = "two-springs"
t_end = 2.0
dt = 0.01

[[forces]]
kind = "gravity"
g = [0.0, -9.81, 0.0]

[[forces]]
kind = "drag"
c = 0.1

[[particles]]
position = [0.0, 0.0, 0.0]
pinned = true

[[particles]]
position = [0.0, -1.0, 0.0]
velocity = [0.5, 0.0, 0.0]
mass = 1.0

[[particles]]
position = [0.0, -3.0, 4.0]
mass = 2

[[springs]]
particles = [0, 1]
k = 100.0
rest_length = 1.0
damping = 0.5

[[springs]]
particles = [2, 1]
k = 50
"#;
    let s = from_toml_str(text, "dir/ignored-stem.toml").unwrap();
    assert_eq!(s.name, "two-springs");
    assert_eq!((s.t_end, s.dt), (2.0, Some(0.01)));
    assert_eq!(s.system.particles().masses(), [f64::INFINITY, 1.0, 2.0]);
    assert_eq!(s.initial.v, [0.0, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0]);
    // Default rest length: the initial distance, |(0, -2, 4)| = sqrt(20).
    assert_eq!(
        s.springs,
        [
            Spring::new(0, 1, 100.0, 1.0),
            Spring::new(2, 1, 50.0, 20f64.sqrt())
        ]
    );
    assert_eq!(
        s.forces,
        [
            // The damped spring and the undamped one: one force, c = 0 on the second.
            ForceSpec::DampedSprings(vec![DampedPair::new(0, 1, 0.5)]),
            ForceSpec::Drag { c: 0.1 },
            ForceSpec::Gravity {
                g: [0.0, -9.81, 0.0]
            },
        ]
    );
    let names: Vec<_> = s.system.force_list().iter().map(|f| f.name()).collect();
    assert_eq!(names, ["damped-spring", "drag", "gravity"]);
    assert_eq!(s.gravity(), Some([0.0, -9.81, 0.0]));
    assert_eq!(s.known_answer, None);
}

#[test]
fn scene_name_defaults_to_the_file_stem() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let path = dir.join("my-scene.toml");
    let text = std::fs::read_to_string(scenes_dir().join("pendulum.toml"))
        .unwrap()
        .replace("name = \"pendulum\"", "");
    std::fs::write(&path, text).unwrap();
    let s = load_file(&path).unwrap();
    assert_eq!(s.name, "my-scene");
    assert_eq!(s.springs, builtin("pendulum").unwrap().springs);
}

#[test]
fn generator_files_take_overrides_and_dt() {
    let s = parse("name = \"soft\"\ndt = 0.002\n[generator]\nkind = \"cloth\"\nn = 5\nk = 100\nc = 0\nt_end = 0.5\n").unwrap();
    assert_eq!(s.name, "soft");
    assert_eq!((s.dt, s.t_end), (Some(0.002), 0.5));
    assert_eq!(s.particle_count(), 25);
    assert!(s.springs.iter().all(|sp| sp.k == 100.0));
    assert_eq!(
        s.forces,
        [
            ForceSpec::Springs,
            ForceSpec::Gravity {
                g: [0.0, -9.81, 0.0]
            }
        ]
    );
    let s = parse("[generator]\nkind = \"chain\"\nn = 3\n").unwrap();
    assert_eq!((s.name.as_str(), s.t_end), ("test", 2.0));
}

#[test]
fn the_oscillator_files_carry_their_known_answers() {
    let s = load_file(scenes_dir().join("damped-oscillator.toml")).unwrap();
    assert_eq!(s.known_answer, Some(KnownAnswer::DampedOscillator));
    assert_eq!(s.known_answer.unwrap().positions(0.0), s.initial.x);
}

/// The ```toml blocks of docs/scenes.md, in order.
fn doc_examples() -> Vec<String> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/scenes.md");
    let text = std::fs::read_to_string(path).unwrap();
    text.split("```toml\n")
        .skip(1)
        .map(|block| block.split("```").next().unwrap().to_string())
        .collect()
}

#[test]
fn the_documented_examples_load_and_the_face_example_faces_up() {
    let examples = doc_examples();
    assert_eq!(examples.len(), 3, "docs/scenes.md has three toml examples");
    for text in &examples {
        parse(text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    }
    let faces_example = examples.iter().find(|t| t.contains("[[faces]]")).unwrap();
    let with_faces = parse(faces_example).unwrap();
    assert_eq!(with_faces.faces, [[0, 2, 1]]);
    // Counter-clockwise seen from +y: (x2 - x0) x (x1 - x0) along +y.
    let [a, b, c] = [0, 2, 1].map(|p| with_faces.initial.position(p));
    let (u, v) = ([b[0] - a[0], b[2] - a[2]], [c[0] - a[0], c[2] - a[2]]);
    assert!(u[1] * v[0] - u[0] * v[1] > 0.0, "normal's y component");
}
