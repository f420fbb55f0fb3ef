//! Fuzzing scenes through every method, in two halves.
//!
//! * **Valid scenes by construction** (`valid_scene`): particles, springs, pins and forces built
//!   within the scene validator's rules, written as a TOML file. Each must parse, set up every
//!   method, and after every step either be finite with its time advanced by exactly dt, or
//!   return a typed error with the state bit-identical to before the step. Every run steps at
//!   least 100 such scenes, each with an acting spring, through every method without a typed
//!   error (counted over scenes drawn outside the proptest runner, so the count can fall short).
//! * **Careless or hostile files** (`scene_text`, `mutated`): parsing never panics; a file that
//!   parses is run with `simulate`, which returns a finite state, finite energies and the time
//!   it reached, or a typed error.
mod common;
use common::run_scene;
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::TestRunner;
use timestep_integrators::{registry, MethodKind, StepError};
use timestep_model::State;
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

/// A free or pinned particle of a valid scene.
#[derive(Debug, Clone)]
struct ValidParticle {
    position: [f64; 3],
    velocity: [f64; 3],
    mass: f64,
    pinned: bool,
}

/// A spring of a valid scene: distinct ends, one spring per pair.
#[derive(Debug, Clone)]
struct ValidSpring {
    ends: (usize, usize),
    k: f64,
    /// `None`: the file omits it (rest length = initial distance).
    rest_length: Option<f64>,
    damping: Option<f64>,
}

/// A scene within the validator's rules, with at least one spring and one free particle.
#[derive(Debug, Clone)]
struct ValidScene {
    particles: Vec<ValidParticle>,
    springs: Vec<ValidSpring>,
    gravity: Option<[f64; 3]>,
    drag: Option<f64>,
    dt: f64,
}

impl ValidScene {
    fn toml(&self) -> String {
        let mut s = format!("name = \"valid\"\nt_end = 1.0\ndt = {:?}\n", self.dt);
        if let Some(g) = self.gravity {
            s += &format!("gravity = [{:?}, {:?}, {:?}]\n", g[0], g[1], g[2]);
        }
        for p in &self.particles {
            let (x, v) = (p.position, p.velocity);
            s += &format!(
                "[[particles]]\nposition = [{:?}, {:?}, {:?}]\nvelocity = [{:?}, {:?}, {:?}]\nmass = {:?}\npinned = {}\n",
                x[0], x[1], x[2], v[0], v[1], v[2], p.mass, p.pinned
            );
        }
        for sp in &self.springs {
            s += &format!(
                "[[springs]]\nparticles = [{}, {}]\nk = {:?}\n",
                sp.ends.0, sp.ends.1, sp.k
            );
            if let Some(l) = sp.rest_length {
                s += &format!("rest_length = {l:?}\n");
            }
            if let Some(c) = sp.damping {
                s += &format!("damping = {c:?}\n");
            }
        }
        if let Some(c) = self.drag {
            s += &format!("[[forces]]\nkind = \"drag\"\nc = {c:?}\n");
        }
        s
    }

    fn has_velocity_forces(&self) -> bool {
        self.drag.is_some_and(|c| c > 0.0)
            || self
                .springs
                .iter()
                .any(|s| s.damping.is_some_and(|c| c > 0.0))
    }
}

fn valid_particle() -> impl Strategy<Value = ValidParticle> {
    (
        prop::array::uniform3(-0.2f64..0.2),
        prop::array::uniform3(-1.0f64..1.0),
        prop_oneof![0.01f64..0.1, 0.1f64..10.0],
        prop::bool::weighted(0.3),
    )
        .prop_map(|(jitter, velocity, mass, pinned)| ValidParticle {
            position: jitter,
            velocity: if pinned { [0.0; 3] } else { velocity },
            mass,
            pinned,
        })
}

fn valid_spring(ends: (usize, usize)) -> impl Strategy<Value = ValidSpring> {
    (
        prop_oneof![1 => Just(0.0), 10 => 1.0f64..1e4],
        prop_oneof![2 => Just(None), 1 => Just(Some(0.0)), 3 => (0.05f64..2.0).prop_map(Some)],
        prop_oneof![2 => Just(None), 1 => Just(Some(0.0)), 2 => (0.0f64..2.0).prop_map(Some)],
    )
        .prop_map(move |(k, rest_length, damping)| ValidSpring {
            ends,
            k,
            rest_length,
            damping,
        })
}

/// 2 to 6 particles spaced 0.5 m apart along x (jittered by at most 0.2 m per axis, so no two
/// coincide), at least one free; 1 to 8 distinct springs; optional gravity and drag.
fn valid_scene() -> impl Strategy<Value = ValidScene> {
    (2usize..=6)
        .prop_flat_map(|n| {
            let pairs: Vec<(usize, usize)> = (0..n)
                .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
                .collect();
            let most = pairs.len().min(8);
            (
                prop::collection::vec(valid_particle(), n),
                prop::sample::subsequence(pairs, 1..=most)
                    .prop_flat_map(|ends| ends.into_iter().map(valid_spring).collect::<Vec<_>>()),
                prop::option::of(prop::array::uniform3(-10.0f64..10.0)),
                prop::option::of(0.0f64..1.0),
                prop_oneof![1e-3f64..1e-2, 1e-2f64..5e-2],
            )
        })
        .prop_map(|(mut particles, springs, gravity, drag, dt)| {
            for (i, p) in particles.iter_mut().enumerate() {
                p.position[0] += 0.5 * i as f64;
            }
            if particles.iter().all(|p| p.pinned) {
                particles[0].pinned = false;
            }
            ValidScene {
                particles,
                springs,
                gravity,
                drag,
                dt,
            }
        })
}

fn bits(s: &State) -> (u64, Vec<u64>, Vec<u64>) {
    let b = |a: &[f64]| a.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    (s.t.to_bits(), b(&s.x), b(&s.v))
}

/// Parse `scene`, set up every method and take `steps` steps of each; assert the step
/// contract after every step. Returns the number of typed step errors.
fn step_valid_scene(scene: &ValidScene, steps: usize) -> Result<usize, TestCaseError> {
    let text = scene.toml();
    let parsed = from_toml_str(&text, "valid.toml")
        .map_err(|e| TestCaseError::fail(format!("a valid scene did not parse: {e}\n{text}")))?;
    prop_assert!(parsed.system.validate_state(&parsed.initial).is_ok());
    prop_assert_eq!(parsed.springs.len(), scene.springs.len());
    prop_assert_eq!(
        parsed.system.depends_on_velocity(),
        scene.has_velocity_forces()
    );
    let dt = parsed.dt.unwrap();
    let mut errors = 0;
    for method in registry() {
        let info = method.info();
        // Nothing in docs/errors.md lets a valid scene with a free particle fail set-up.
        let mut stepper = method
            .init(&parsed.system)
            .map_err(|e| TestCaseError::fail(format!("{}: init failed: {e}\n{text}", info.name)))?;
        let mut state = parsed.initial.clone();
        for k in 0..steps {
            let before = state.clone();
            match stepper.step(&parsed.system, &mut state, dt) {
                Ok(_) => {
                    prop_assert!(
                        state.is_finite(),
                        "{} step {}: non-finite\n{}",
                        info.name,
                        k,
                        text
                    );
                    prop_assert_eq!(state.t, before.t + dt, "{} step {}", info.name, k);
                }
                Err(e) => {
                    // Only the implicit solve may fail, and it must leave the state alone.
                    prop_assert!(
                        info.kind == MethodKind::Implicit
                            && matches!(e, StepError::SolveFailed { .. }),
                        "{} step {}: unexpected error {}",
                        info.name,
                        k,
                        e
                    );
                    prop_assert_eq!(
                        bits(&state),
                        bits(&before),
                        "{} changed the state on error",
                        info.name
                    );
                    errors += 1;
                    break;
                }
            }
        }
    }
    Ok(errors)
}

#[test]
fn at_least_100_valid_scenes_with_springs_step_through_every_method() {
    // The scenes are drawn from the strategy directly (a deterministic runner's rng), not run
    // through `runner.run`, which stops at the first failing case: every scene is stepped, a
    // broken step contract is collected, and a scene counts only if it really stepped (a
    // spring with stiffness acting on a free particle, and every method took every step
    // without a typed error), so the count can fall below 100 on its own.
    const SCENES: usize = 120;
    const STEPS: usize = 5;
    let mut runner = TestRunner::deterministic();
    let strategy = valid_scene();
    let (mut stepped, mut with_damping) = (0usize, 0usize);
    let mut broken = Vec::new();
    for _ in 0..SCENES {
        let scene = strategy.new_tree(&mut runner).unwrap().current();
        let acting_spring = scene.springs.iter().any(|s| {
            s.k > 0.0 && (!scene.particles[s.ends.0].pinned || !scene.particles[s.ends.1].pinned)
        });
        match step_valid_scene(&scene, STEPS) {
            Err(e) => broken.push(e.to_string()),
            Ok(errors) => {
                if errors == 0 && acting_spring {
                    stepped += 1;
                    with_damping += usize::from(scene.has_velocity_forces());
                }
            }
        }
    }
    assert!(
        broken.is_empty(),
        "{} of {SCENES} valid scenes broke the step contract; first: {}",
        broken.len(),
        broken[0]
    );
    assert!(
        stepped >= 100,
        "only {stepped} of {SCENES} valid scenes with an acting spring stepped {STEPS} steps \
         through every method"
    );
    assert!(
        with_damping >= 30,
        "only {with_damping} of them with velocity-dependent forces"
    );
}

/// Run a file that may be invalid: it parses or fails with a typed error (no panic); if it
/// parses, every method set up on it runs to t_end (at most 20 steps) with `simulate`, which
/// keeps the state finite and reports divergence instead of returning NaN.
fn exercise(text: &str) {
    let Ok(mut scene) = from_toml_str(text, "fuzz.toml") else {
        return;
    };
    assert!(
        scene.system.validate_state(&scene.initial).is_ok(),
        "a parsed scene has an invalid state:\n{text}"
    );
    let dt = scene.dt.unwrap_or(0.01);
    scene.t_end = scene.t_end.min(20.0 * dt);
    let t_end = scene.t_end;
    for method in registry() {
        let name = method.info().name;
        // `run_scene` panics if set-up or `simulate` fails on this parsed scene.
        let (state, summary) = run_scene(&scene, method.as_ref(), dt);
        assert!(state.is_finite(), "{name}: non-finite state\n{text}");
        // A finite state whose energy overflows (a velocity of 1e308 m/s) starts with an
        // infinite energy; from a finite start the energies stay finite.
        if summary.energy_initial.is_finite() {
            assert!(
                summary.energy_final.is_finite() && summary.energy_max.is_finite(),
                "{name}\n{text}"
            );
        }
        // `planned_steps` is 0 when dt exceeds the duration by more than 1e9 (step_count's
        // round-off allowance): such a run does nothing (reported to the simulate owner).
        if !summary.diverged() && summary.planned_steps > 0 {
            assert_eq!(
                state.t, t_end,
                "{name}: stopped early without a reason\n{text}"
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(160))]

    #[test]
    fn generated_scene_files_parse_or_fail_cleanly_and_run(text in scene_text()) {
        exercise(&text);
    }

    #[test]
    fn mutated_scene_files_parse_or_fail_cleanly_and_run(text in mutated()) {
        exercise(&text);
    }
}

#[test]
fn the_generators_reach_what_they_are_for() {
    use proptest::strategy::ValueTree;
    let mut runner = TestRunner::deterministic();
    // The valid generator: every scene parses and validates, with springs of every kind.
    let (mut parsed, mut damped, mut pinned, mut natural, mut zero_rest, mut set_rest) =
        (0, 0, 0, 0, 0, 0);
    for _ in 0..300 {
        let scene = valid_scene().new_tree(&mut runner).unwrap().current();
        let text = scene.toml();
        let s = from_toml_str(&text, "v.toml").unwrap_or_else(|e| panic!("{e}\n{text}"));
        assert!(s.system.validate_state(&s.initial).is_ok(), "{text}");
        assert!(!s.springs.is_empty());
        parsed += 1;
        damped += usize::from(scene.has_velocity_forces());
        pinned += usize::from(scene.particles.iter().any(|p| p.pinned));
        for sp in &scene.springs {
            match sp.rest_length {
                None => natural += 1,
                Some(0.0) => zero_rest += 1,
                Some(_) => set_rest += 1,
            }
        }
    }
    assert_eq!(parsed, 300);
    for (what, count) in [("damped", damped), ("pinned", pinned)] {
        assert!(count >= 60, "only {count} of 300 valid scenes {what}");
    }
    for (what, count) in [
        ("natural", natural),
        ("zero", zero_rest),
        ("given", set_rest),
    ] {
        assert!(count >= 60, "only {count} springs with {what} rest length");
    }
    // The careless generator: both outcomes, so neither the parser's error paths nor the
    // stepping of parsed files go unvisited.
    let valid = (0..500)
        .filter(|_| {
            let text = scene_text().new_tree(&mut runner).unwrap().current();
            from_toml_str(&text, "f.toml").is_ok()
        })
        .count();
    assert!(
        (25..=475).contains(&valid),
        "{valid} of 500 careless files are valid scenes"
    );
}
