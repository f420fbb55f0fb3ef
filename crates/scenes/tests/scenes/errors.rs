use crate::util::{allocated_by, parse, parse_err, two_particles, FILE};
use timestep_scenes::{
    builtin, chain, cloth, load, GeneratorOverrides, SceneError, MEMORY_LIMIT_BYTES,
};

/// The field of an `InvalidValue`, panicking on any other variant.
fn invalid_field(e: &SceneError) -> &str {
    match e {
        SceneError::InvalidValue { field, file, .. } => {
            assert_eq!(file, FILE);
            field
        }
        other => panic!("expected InvalidValue, got {other:?}"),
    }
}

fn assert_invalid(text: &str, field: &str) -> String {
    let e = parse_err(text);
    assert_eq!(invalid_field(&e), field, "message: {e}");
    let msg = e.to_string();
    assert!(msg.contains(field), "{msg}");
    msg
}

#[test]
fn the_valid_two_particle_scene_parses() {
    let s = parse(&two_particles("", "mass = 1.0", "k = 1.0")).unwrap();
    assert_eq!(s.name, "test");
    assert_eq!(s.springs[0].rest_length, 1.0);
}

#[test]
fn non_finite_numbers_name_their_field() {
    // TOML has nan and inf literals; each must be refused where it appears.
    let cases = [
        (
            two_particles("", "mass = nan", "k = 1.0"),
            "particles[1].mass",
        ),
        (
            two_particles("", "mass = inf", "k = 1.0"),
            "particles[1].mass",
        ),
        (
            two_particles("", "mass = 1.0\nvelocity = [0.0, -inf, 0.0]", "k = 1.0"),
            "particles[1].velocity",
        ),
        (two_particles("", "mass = 1.0", "k = nan"), "springs[0].k"),
        (two_particles("", "mass = 1.0", "k = +inf"), "springs[0].k"),
        (
            two_particles("", "mass = 1.0", "k = 1.0\nrest_length = nan"),
            "springs[0].rest_length",
        ),
        (
            two_particles("", "mass = 1.0", "k = 1.0\ndamping = inf"),
            "springs[0].damping",
        ),
        (two_particles("dt = nan", "mass = 1.0", "k = 1.0"), "dt"),
        (
            two_particles("gravity = [0.0, -inf, 0.0]", "mass = 1.0", "k = 1.0"),
            "gravity",
        ),
        (
            two_particles("", "mass = 1.0", "k = 1.0") + "[[forces]]\nkind = \"drag\"\nc = nan\n",
            "forces[0].c",
        ),
        (
            two_particles("", "mass = 1.0", "k = 1.0")
                + "[[forces]]\nkind = \"gravity\"\ng = [nan, 0.0, 0.0]\n",
            "forces[0].g",
        ),
    ];
    for (text, field) in &cases {
        let msg = assert_invalid(text, field);
        assert!(msg.contains("finite"), "{msg}");
    }
    // Position of particle 0 (pinned) and t_end.
    let text = two_particles("", "mass = 1.0", "k = 1.0").replacen(
        "position = [0.0, 0.0, 0.0]",
        "position = [0.0, nan, 0.0]",
        1,
    );
    assert_invalid(&text, "particles[0].position");
    let text = two_particles("", "mass = 1.0", "k = 1.0").replace("t_end = 1.0", "t_end = inf");
    assert_invalid(&text, "t_end");
}

#[test]
fn bad_masses_are_refused_on_free_particles_only() {
    let msg = assert_invalid(
        &two_particles("", "mass = -1.0", "k = 1.0"),
        "particles[1].mass",
    );
    assert!(msg.contains("-1"), "{msg}");
    assert_invalid(
        &two_particles("", "mass = 0.0", "k = 1.0"),
        "particles[1].mass",
    );
    assert_invalid(&two_particles("", "", "k = 1.0"), "particles[1].mass");
    // A pinned particle may have mass 0 (it is ignored), or none.
    let text = two_particles("", "mass = 1.0", "k = 1.0").replacen(
        "pinned = true",
        "pinned = true\nmass = 0.0",
        1,
    );
    assert!(parse(&text).is_ok());
}

#[test]
fn times_must_be_positive() {
    for (top, field) in [("dt = 0.0", "dt"), ("dt = -0.01", "dt")] {
        assert_invalid(&two_particles(top, "mass = 1.0", "k = 1.0"), field);
    }
    for t in ["0.0", "-1.0"] {
        let text = two_particles("", "mass = 1.0", "k = 1.0")
            .replace("t_end = 1.0", &format!("t_end = {t}"));
        assert_invalid(&text, "t_end");
    }
    let text = two_particles("", "mass = 1.0", "k = 1.0").replace("t_end = 1.0", "");
    let msg = assert_invalid(&text, "t_end");
    assert!(msg.contains("missing"), "{msg}");
    // A valid dt is kept.
    let s = parse(&two_particles("dt = 0.01", "mass = 1.0", "k = 1.0")).unwrap();
    assert_eq!(s.dt, Some(0.01));
}

#[test]
fn negative_coefficients_are_refused() {
    assert_invalid(&two_particles("", "mass = 1.0", "k = -5.0"), "springs[0].k");
    assert_invalid(
        &two_particles("", "mass = 1.0", "k = 1.0\nrest_length = -1.0"),
        "springs[0].rest_length",
    );
    assert_invalid(
        &two_particles("", "mass = 1.0", "k = 1.0\ndamping = -0.5"),
        "springs[0].damping",
    );
    let text =
        two_particles("", "mass = 1.0", "k = 1.0") + "[[forces]]\nkind = \"drag\"\nc = -0.1\n";
    assert_invalid(&text, "forces[0].c");
}

#[test]
fn unknown_force_kind_lists_the_valid_kinds() {
    let text =
        two_particles("", "mass = 1.0", "k = 1.0") + "[[forces]]\nkind = \"wind\"\nc = 1.0\n";
    match parse_err(&text) {
        SceneError::UnknownForce { file, kind, valid } => {
            assert_eq!((file.as_str(), kind.as_str()), (FILE, "wind"));
            assert!(
                valid.contains("drag") && valid.contains("gravity"),
                "{valid}"
            );
        }
        other => panic!("expected UnknownForce, got {other:?}"),
    }
}

#[test]
fn force_parameters_must_fit_their_kind() {
    let base = two_particles("", "mass = 1.0", "k = 1.0");
    assert_invalid(
        &(base.clone() + "[[forces]]\nkind = \"drag\"\n"),
        "forces[0].c",
    );
    assert_invalid(
        &(base.clone() + "[[forces]]\nkind = \"drag\"\nc = 1.0\ng = [0.0, 0.0, 0.0]\n"),
        "forces[0].g",
    );
    assert_invalid(
        &(base.clone() + "[[forces]]\nkind = \"gravity\"\n"),
        "forces[0].g",
    );
    assert_invalid(
        &(base.clone() + "[[forces]]\nkind = \"gravity\"\ng = [0.0, -1.0, 0.0]\nc = 1.0\n"),
        "forces[0].c",
    );
    let twice = "[[forces]]\nkind = \"drag\"\nc = 1.0\n[[forces]]\nkind = \"drag\"\nc = 2.0\n";
    assert!(assert_invalid(&(base.clone() + twice), "forces[1].kind").contains("twice"));
    let text = two_particles("gravity = [0.0, -9.81, 0.0]", "mass = 1.0", "k = 1.0")
        + "[[forces]]\nkind = \"gravity\"\ng = [0.0, -1.0, 0.0]\n";
    assert!(assert_invalid(&text, "forces[0].kind").contains("top-level"));
}

#[test]
fn out_of_range_indices_name_the_spring() {
    let text = two_particles("", "mass = 1.0", "k = 1.0")
        .replace("particles = [0, 1]", "particles = [0, 5]");
    match parse_err(&text) {
        SceneError::IndexOutOfRange {
            field,
            index,
            count,
            ..
        } => {
            assert_eq!(
                (field.as_str(), index, count),
                ("springs[0].particles", 5, 2)
            );
        }
        other => panic!("expected IndexOutOfRange, got {other:?}"),
    }
    // A negative index is a type error.
    let text = two_particles("", "mass = 1.0", "k = 1.0")
        .replace("particles = [0, 1]", "particles = [-1, 1]");
    assert!(matches!(parse_err(&text), SceneError::Parse { .. }));
}

#[test]
fn duplicate_springs_in_either_order_are_refused() {
    let text =
        two_particles("", "mass = 1.0", "k = 1.0") + "[[springs]]\nparticles = [1, 0]\nk = 2.0\n";
    match parse_err(&text) {
        SceneError::DuplicateSpring {
            first,
            second,
            i,
            j,
            ..
        } => {
            assert_eq!((first, second, i, j), (0, 1, 1, 0));
        }
        other => panic!("expected DuplicateSpring, got {other:?}"),
    }
}

#[test]
fn self_springs_are_refused() {
    let text = two_particles("", "mass = 1.0", "k = 1.0")
        .replace("particles = [0, 1]", "particles = [1, 1]");
    match parse_err(&text) {
        SceneError::SelfSpring {
            spring, particle, ..
        } => assert_eq!((spring, particle), (0, 1)),
        other => panic!("expected SelfSpring, got {other:?}"),
    }
}

#[test]
fn unknown_keys_are_named_with_their_path() {
    let base = two_particles("", "mass = 1.0", "k = 1.0");
    let cases = [
        (
            two_particles("t_ned = 3.0", "mass = 1.0", "k = 1.0"),
            "t_ned",
            "t_end",
        ),
        (
            two_particles("", "mas = 1.0", "k = 1.0"),
            "particles[1].mas",
            "mass",
        ),
        (
            two_particles("", "mass = 1.0", "k = 1.0\nstiffness = 2.0"),
            "springs[0].stiffness",
            "rest_length",
        ),
        (
            base.clone() + "[[forces]]\nkind = \"drag\"\ncoefficient = 1.0\n",
            "forces[0].coefficient",
            "kind",
        ),
        (
            "[generator]\nkind = \"chain\"\nn = 4\nsize = 3\n".to_string(),
            "generator.size",
            "gravity",
        ),
    ];
    for (text, key, valid) in &cases {
        let e = parse_err(text);
        match &e {
            SceneError::UnknownKey { key: k, .. } => assert_eq!(k, key),
            other => panic!("expected UnknownKey, got {other:?}"),
        }
        assert!(
            e.to_string().contains(valid),
            "the message lists valid keys: {e}"
        );
    }
}

#[test]
fn missing_fields_are_parse_errors_with_a_line() {
    // The second spring (line 14 on) lacks k.
    let text = two_particles("", "mass = 1.0", "k = 1.0") + "[[springs]]\nparticles = [1, 0]\n";
    match parse_err(&text) {
        SceneError::Parse { line, message, .. } => {
            assert!(message.contains("missing field `k`"), "{message}");
            assert!(line >= 14, "line {line}\n{text}");
        }
        other => panic!("expected Parse, got {other:?}"),
    }
    let text = "t_end = 1.0\n[[particles]]\nmass = 1.0\n";
    match parse_err(text) {
        SceneError::Parse { message, .. } => assert!(message.contains("position"), "{message}"),
        other => panic!("expected Parse, got {other:?}"),
    }
}

#[test]
fn wrong_types_point_at_their_line() {
    let text = two_particles("", "mass = \"heavy\"", "k = 1.0");
    let mass_line = 1 + text.lines().position(|l| l.starts_with("mass")).unwrap();
    match parse_err(&text) {
        SceneError::Parse {
            line,
            column,
            message,
            ..
        } => {
            assert_eq!((line, column), (mass_line, 8), "{message}");
        }
        other => panic!("expected Parse, got {other:?}"),
    }
    // A position with two components.
    let text =
        two_particles("", "mass = 1.0", "k = 1.0").replacen("[0.0, 0.0, 0.0]", "[0.0, 0.0]", 1);
    assert!(matches!(
        parse_err(&text),
        SceneError::Parse { line: 5, .. }
    ));
    // n as a float.
    let e = parse_err("[generator]\nkind = \"chain\"\nn = 4.5\n");
    assert!(matches!(e, SceneError::Parse { line: 3, .. }), "{e:?}");
}

#[test]
fn malformed_toml_gives_the_line_and_column() {
    let text = "name = \"x\"\nt_end = 1.0\ndt = \n[[particles]]\n";
    match parse_err(text) {
        SceneError::Parse {
            file, line, column, ..
        } => {
            assert_eq!(file, FILE);
            assert_eq!((line, column), (3, 6));
        }
        other => panic!("expected Parse, got {other:?}"),
    }
    let e = parse_err("t_end = 1.0\n\n[[particles]\n");
    assert!(matches!(e, SceneError::Parse { line: 3, .. }), "{e:?}");
    assert!(e.to_string().starts_with("test.toml:3:"), "{e}");
}

#[test]
fn too_small_generators_are_refused() {
    let d = GeneratorOverrides::default();
    assert!(matches!(
        chain(1, &d),
        Err(SceneError::TooSmall {
            generator: "chain",
            n: 1,
            min: 2
        })
    ));
    assert!(matches!(
        chain(0, &d),
        Err(SceneError::TooSmall { n: 0, .. })
    ));
    assert!(matches!(
        cloth(2, &d),
        Err(SceneError::TooSmall {
            generator: "cloth",
            n: 2,
            min: 3
        })
    ));
    assert!(matches!(
        builtin("cloth-2"),
        Err(SceneError::TooSmall { n: 2, .. })
    ));
    let msg = assert_invalid("[generator]\nkind = \"cloth\"\nn = 2\n", "generator.n");
    assert!(msg.contains("at least 3"), "{msg}");
}

#[test]
fn huge_generators_are_refused_before_allocating() {
    let d = GeneratorOverrides::default();
    for (name, n) in [
        ("cloth", 3000usize),
        ("cloth", 1 << 20),
        ("cloth", usize::MAX),
        ("chain", 1 << 40),
    ] {
        let (bytes, result) = allocated_by(|| {
            if name == "cloth" {
                cloth(n, &d)
            } else {
                chain(n, &d)
            }
        });
        match result {
            Err(SceneError::TooLarge {
                generator,
                n: got,
                estimated_bytes,
                limit_bytes,
            }) => {
                assert_eq!((generator, got), (name, n));
                assert_eq!(limit_bytes, MEMORY_LIMIT_BYTES);
                assert!(estimated_bytes > limit_bytes);
            }
            other => panic!("{name}-{n}: expected TooLarge, got {other:?}"),
        }
        assert!(
            bytes < 64 * 1024,
            "{name}-{n}: allocated {bytes} bytes before refusing"
        );
    }
    assert!(matches!(
        builtin("cloth-123456789012345678901234567890"),
        Err(SceneError::TooLarge { .. })
    ));
    let msg = assert_invalid("[generator]\nkind = \"cloth\"\nn = 100000\n", "generator.n");
    assert!(msg.contains("limit"), "{msg}");
    // The largest standard scene is well inside the limit, and the counter does count.
    let (bytes, result) = allocated_by(|| cloth(64, &d));
    assert!(result.is_ok());
    assert!(bytes > 1 << 20, "cloth-64 allocated only {bytes} bytes?");
}

#[test]
fn all_pinned_and_empty_scenes_are_refused() {
    let text = two_particles("", "mass = 1.0\npinned = true", "k = 1.0");
    assert!(matches!(
        parse_err(&text),
        SceneError::AllPinned { count: 2, .. }
    ));
    assert!(matches!(
        parse_err("t_end = 1.0\nparticles = []\n"),
        SceneError::Empty { .. }
    ));
    // Neither particles nor a generator; both.
    assert_invalid("t_end = 1.0\n", "particles");
    assert_invalid("", "particles");
    let both =
        two_particles("", "mass = 1.0", "k = 1.0") + "[generator]\nkind = \"chain\"\nn = 3\n";
    assert_invalid(&both, "generator");
}

#[test]
fn coincident_ends_need_rest_length_zero() {
    let text = two_particles("", "mass = 1.0", "k = 1.0\nrest_length = 0.5")
        .replace("[1.0, 0.0, 0.0]", "[0.0, 0.0, 0.0]");
    let msg = assert_invalid(&text, "springs[0].rest_length");
    assert!(msg.contains("coincide") && msg.contains("0.5"), "{msg}");
    // Coincident ends with the default rest length (the distance, 0) are a linear spring.
    let text =
        two_particles("", "mass = 1.0", "k = 1.0").replace("[1.0, 0.0, 0.0]", "[0.0, 0.0, 0.0]");
    assert_eq!(parse(&text).unwrap().springs[0].rest_length, 0.0);
}

#[test]
fn pinned_particles_cannot_move() {
    let text = two_particles("", "mass = 1.0", "k = 1.0").replacen(
        "pinned = true",
        "pinned = true\nvelocity = [0.0, 1.0, 0.0]",
        1,
    );
    assert_invalid(&text, "particles[0].velocity");
}

#[test]
fn generator_form_errors_name_the_key() {
    assert_invalid(
        "t_end = 1.0\n[generator]\nkind = \"chain\"\nn = 3\n",
        "t_end",
    );
    assert_invalid(
        "gravity = [0, 0, 0]\n[generator]\nkind = \"chain\"\nn = 3\n",
        "gravity",
    );
    assert_invalid("[generator]\nkind = \"rope\"\nn = 3\n", "generator.kind");
    assert_invalid(
        "[generator]\nkind = \"chain\"\nn = 3\nk = -1.0\n",
        "generator.k",
    );
    assert_invalid(
        "[generator]\nkind = \"chain\"\nn = 3\nc = nan\n",
        "generator.c",
    );
    assert_invalid(
        "[generator]\nkind = \"cloth\"\nn = 3\nt_end = 0\n",
        "generator.t_end",
    );
    assert_invalid(
        "[generator]\nkind = \"cloth\"\nn = 3\ngravity = [0, inf, 0]\n",
        "generator.gravity",
    );
    assert_invalid("dt = -1\n[generator]\nkind = \"cloth\"\nn = 3\n", "dt");
    let bad = GeneratorOverrides {
        k: Some(f64::NAN),
        ..Default::default()
    };
    match chain(4, &bad) {
        Err(SceneError::InvalidValue { field, .. }) => assert_eq!(field, "k"),
        other => panic!("expected InvalidValue, got {other:?}"),
    }
}

#[test]
fn known_answer_claims_are_checked() {
    assert_invalid(
        &two_particles("known_answer = \"pendulum\"", "mass = 1.0", "k = 1.0"),
        "known_answer",
    );
    // k = 1 but rest length 1 (the default): not the oscillator.
    let msg = assert_invalid(
        &two_particles("known_answer = \"oscillator\"", "mass = 1.0", "k = 1.0"),
        "known_answer",
    );
    assert!(msg.contains("springs"), "{msg}");
    let ok = two_particles(
        "known_answer = \"oscillator\"",
        "mass = 1.0",
        "k = 1.0\nrest_length = 0.0",
    );
    assert!(parse(&ok.replace("t_end = 1.0", "t_end = 10.0")).is_ok());
}

#[test]
fn unknown_names_and_missing_files() {
    for name in ["nope", "chain-", "chain-x", "cloth-3a", "Oscillator"] {
        match load(name) {
            Err(SceneError::UnknownScene { name: n, valid }) => {
                assert_eq!(n, name);
                assert!(valid.contains("cloth-N"), "{valid}");
            }
            other => panic!("{name}: expected UnknownScene, got {other:?}"),
        }
    }
    match load("/nonexistent/dir/scene.toml") {
        Err(e @ SceneError::Io { .. }) => {
            assert!(e.to_string().contains("/nonexistent/dir/scene.toml"))
        }
        other => panic!("expected Io, got {other:?}"),
    }
}

#[test]
fn a_dt_that_cannot_advance_time_at_t_end_is_refused() {
    // t_end + dt == t_end in f64: time would stand still before the end.
    for (t_end, dt) in [("1e300", "0.1"), ("1.0", "1e-17"), ("10.0", "5e-324")] {
        let text = two_particles(&format!("dt = {dt}"), "mass = 1.0", "k = 1.0")
            .replace("t_end = 1.0", &format!("t_end = {t_end}"));
        let msg = assert_invalid(&text, "dt");
        assert!(msg.contains("too small to advance time at t_end"), "{msg}");
    }
    let e = parse_err("dt = 0.1\n[generator]\nkind = \"chain\"\nn = 4\nt_end = 1e300\n");
    assert_eq!(invalid_field(&e), "dt", "{e}");
    // The smallest dt that still advances 1.0 is accepted: 1 + 2^-52 != 1.
    let text = two_particles("dt = 2.220446049250313e-16", "mass = 1.0", "k = 1.0");
    assert_eq!(parse(&text).unwrap().dt, Some(f64::EPSILON));
}

/// The two-particle scene with a third particle and these `[[faces]]` particle lists.
fn with_faces(faces: &[&str]) -> String {
    let mut text = two_particles("", "mass = 1.0", "k = 1.0")
        + "[[particles]]\nposition = [0.0, 1.0, 0.0]\nmass = 1.0\n";
    for f in faces {
        text += &format!("[[faces]]\nparticles = {f}\n");
    }
    text
}

#[test]
fn faces_need_three_distinct_particles_in_range() {
    assert_eq!(
        parse(&with_faces(&["[0, 1, 2]"])).unwrap().faces,
        [[0, 1, 2]]
    );
    match parse_err(&with_faces(&["[0, 1, 2]", "[2, 1]"])) {
        SceneError::FaceTooSmall { face, count, .. } => assert_eq!((face, count), (1, 2)),
        other => panic!("expected FaceTooSmall, got {other:?}"),
    }
    let e = parse_err(&with_faces(&["[0, 1, 0]"]));
    match &e {
        SceneError::RepeatedFaceParticle { face, particle, .. } => {
            assert_eq!((*face, *particle), (0, 0))
        }
        other => panic!("expected RepeatedFaceParticle, got {other:?}"),
    }
    assert!(e.to_string().contains("faces[0].particles"), "{e}");
    match parse_err(&with_faces(&["[0, 1, 2]", "[0, 1, 2, 3]"])) {
        SceneError::IndexOutOfRange {
            field,
            index,
            count,
            ..
        } => assert_eq!((field.as_str(), index, count), ("faces[1].particles", 3, 3)),
        other => panic!("expected IndexOutOfRange, got {other:?}"),
    }
    match parse_err(
        &with_faces(&["[0, 1, 2]"]).replace("particles = [0, 1, 2]", "vertices = [0, 1, 2]"),
    ) {
        SceneError::UnknownKey { key, .. } => assert_eq!(key, "faces[0].vertices"),
        other => panic!("expected UnknownKey, got {other:?}"),
    }
    // A generator makes its own faces.
    let text = "[generator]\nkind = \"cloth\"\nn = 3\n[[faces]]\nparticles = [0, 1, 2]\n";
    assert!(assert_invalid(text, "faces").contains("the generator makes the faces"));
}
