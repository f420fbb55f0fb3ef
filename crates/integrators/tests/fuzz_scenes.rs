//! Random and mutated scene files: parsing never panics, and every scene that parses
//! survives a few steps of every method (each step Ok or a typed error, never a panic).
use proptest::prelude::*;
use timestep_integrators::registry;
use timestep_scenes::from_toml_str;

/// Numbers a careless or hostile file might hold.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        30 => (0.1f64..3.0).prop_map(|x| format!("{x:.3}")),
        1 => Just("0.0".to_string()),
        1 => Just("-1.0".to_string()),
        1 => Just("nan".to_string()),
        1 => Just("inf".to_string()),
        1 => Just("1e308".to_string()),
        1 => Just("1e-300".to_string()),
        4 => (1.0f64..1e4).prop_map(|x| format!("{x:.1}")),
    ]
}

fn index() -> impl Strategy<Value = String> {
    prop_oneof![
        30 => (0usize..4).prop_map(|i| i.to_string()),
        1 => Just("7".into()),
        1 => Just("-1".into()),
    ]
}

fn particle() -> impl Strategy<Value = String> {
    (number(), number(), number(), number(), prop::bool::weighted(0.3), number()).prop_map(|(x, y, z, m, pinned, vx)| {
        let vx = if pinned { "0.0".to_string() } else { vx };
        format!("[[particles]]\nposition = [{x}, {y}, {z}]\nvelocity = [{vx}, 0.0, 0.0]\nmass = {m}\npinned = {pinned}\n")
    })
}

fn spring() -> impl Strategy<Value = String> {
    (
        index(),
        index(),
        number(),
        prop::option::of(number()),
        prop::option::of(number()),
    )
        .prop_map(|(i, j, k, l, c)| {
            let mut s = format!("[[springs]]\nparticles = [{i}, {j}]\nk = {k}\n");
            if let Some(l) = l {
                s += &format!("rest_length = {l}\n");
            }
            if let Some(c) = c {
                s += &format!("damping = {c}\n");
            }
            s
        })
}

fn scene_text() -> impl Strategy<Value = String> {
    (
        prop::collection::vec(particle(), 1..5),
        prop::collection::vec(spring(), 0..4),
        number(),
        prop::option::of(number()),
        any::<bool>(),
        prop_oneof![4 => Just("drag"), 1 => Just("wind")],
    )
        .prop_map(|(ps, ss, t_end, dt, with_force, kind)| {
            let mut s = format!("name = \"fuzz\"\nt_end = {t_end}\n");
            if let Some(dt) = dt {
                s += &format!("dt = {dt}\n");
            }
            s += "gravity = [0.0, -9.81, 0.0]\n";
            for p in ps {
                s += &p;
            }
            for sp in ss {
                s += &sp;
            }
            if with_force {
                s += &format!("[[forces]]\nkind = \"{kind}\"\nc = 0.1\n");
            }
            s
        })
}

/// A scene text with one byte deleted, duplicated or replaced.
fn mutated() -> impl Strategy<Value = String> {
    (
        scene_text(),
        any::<prop::sample::Index>(),
        0u8..3,
        any::<u8>(),
    )
        .prop_map(|(text, at, op, byte)| {
            let mut bytes = text.into_bytes();
            if bytes.is_empty() {
                return String::new();
            }
            let i = at.index(bytes.len());
            match op {
                0 => {
                    bytes.remove(i);
                }
                1 => bytes.insert(i, bytes[i]),
                _ => bytes[i] = byte,
            }
            String::from_utf8_lossy(&bytes).into_owned()
        })
}

fn exercise(text: &str) {
    let Ok(scene) = from_toml_str(text, "fuzz.toml") else {
        return;
    };
    if scene.system.validate_state(&scene.initial).is_err() {
        return;
    }
    let dt = scene.dt.unwrap_or(0.01);
    for method in registry() {
        let Ok(mut stepper) = method.init(&scene.system) else {
            continue;
        };
        let mut state = scene.initial.clone();
        for _ in 0..3 {
            if stepper.step(&scene.system, &mut state, dt).is_err() {
                break;
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(160))]

    #[test]
    fn generated_scene_files_parse_or_fail_cleanly_and_step(text in scene_text()) {
        exercise(&text);
    }

    #[test]
    fn mutated_scene_files_parse_or_fail_cleanly_and_step(text in mutated()) {
        exercise(&text);
    }
}

#[test]
fn the_generator_reaches_valid_scenes() {
    // Guard against a fuzzer that only ever exercises the parser's error paths.
    let text = "name = \"ok\"\nt_end = 1.0\n[[particles]]\nposition = [0.0, 0.0, 0.0]\nmass = 1.0\npinned = true\n[[particles]]\nposition = [1.0, 0.0, 0.0]\nmass = 1.0\n[[springs]]\nparticles = [0, 1]\nk = 10.0\n";
    let scene = from_toml_str(text, "ok.toml").unwrap();
    assert_eq!(scene.system.particle_count(), 2);
    exercise(text);
}

#[test]
fn a_fair_share_of_generated_files_are_valid_scenes() {
    // Guard against a fuzzer that only ever reaches the parser's error paths.
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let valid = (0..500)
        .filter(|_| {
            let text = scene_text().new_tree(&mut runner).unwrap().current();
            from_toml_str(&text, "f.toml")
                .is_ok_and(|s| s.system.validate_state(&s.initial).is_ok())
        })
        .count();
    assert!(
        valid >= 25,
        "only {valid} of 500 generated files are valid scenes"
    );
}
