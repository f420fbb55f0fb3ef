//! The reference: converged against the closed form, its check, the cache and its key.
use timestep_precision::{position_error, scene_hash, PrecisionError, Reference, ReferenceOptions};
use timestep_scenes::builtin;

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_oscillator_reference_passes_its_check_and_matches_the_closed_form() {
    let scene = builtin("oscillator").unwrap();
    let opts = ReferenceOptions::default();
    let r = Reference::obtain(&scene, 10.0, None, &opts).unwrap();
    assert_eq!(r.method, "rk4");
    assert_eq!(r.check_dt, r.dt / 2.0);
    assert!(r.check_difference <= opts.tolerance, "{}", r.description);
    // The check bounds the true error: rk4's error at dt is 16/15 of the dt vs dt/2 gap.
    let exact = scene.known_answer.unwrap().positions(10.0);
    let truth = position_error(&r, &exact);
    assert!(
        truth <= 2.0 * r.check_difference + 1e-13,
        "{truth} vs {}",
        r.check_difference
    );
    assert!(r.description.contains("dt/2 differs by"));
}

#[test]
fn a_coarse_first_dt_is_halved_until_the_check_passes() {
    let scene = builtin("oscillator").unwrap();
    let opts = ReferenceOptions {
        dt: Some(0.25),
        tolerance: 1e-7,
        max_halvings: 10,
        ..ReferenceOptions::default()
    };
    let r = Reference::obtain(&scene, 10.0, None, &opts).unwrap();
    assert!(r.halvings > 0);
    assert_eq!(r.dt, 0.25 / 2f64.powi(r.halvings as i32));
    assert!(r.check_difference <= 1e-7);
    // One halving fewer fails the check.
    let fewer = ReferenceOptions {
        max_halvings: r.halvings - 1,
        max_check: 1e-7,
        ..opts
    };
    assert!(Reference::obtain(&scene, 10.0, None, &fewer).is_err());
}

#[test]
fn an_unconvergeable_reference_is_a_typed_error_naming_the_scene() {
    let scene = builtin("pendulum").unwrap();
    let opts = ReferenceOptions {
        dt: Some(0.05),
        tolerance: 1e-12,
        max_halvings: 1,
        max_check: 1e-12,
        ..ReferenceOptions::default()
    };
    match Reference::obtain(&scene, 1.0, None, &opts) {
        Err(e @ PrecisionError::ReferenceNotConverged { .. }) => {
            assert!(e.to_string().contains("'pendulum'"), "{e}")
        }
        other => panic!("expected ReferenceNotConverged, got {other:?}"),
    }
}

#[test]
fn a_check_run_over_the_reference_budget_ends_the_halving() {
    let scene = builtin("pendulum").unwrap();
    let opts = ReferenceOptions {
        dt: Some(0.01),
        tolerance: 1e-15,
        budget: 1e-9,
        max_check: 1.0,
        ..ReferenceOptions::default()
    };
    let r = Reference::obtain(&scene, 1.0, None, &opts).unwrap();
    assert_eq!(r.halvings, 0);
    assert_eq!(r.checks, vec![(0.01, r.check_difference)]);
    assert!(r.check_difference > opts.tolerance);
    assert_eq!(r.resolved_error, 100.0 * r.check_difference);
    assert!(
        r.description.contains("above the 1e-15 m target"),
        "{}",
        r.description
    );
}

#[test]
fn the_cache_is_reused_for_the_same_content_only() {
    let dir = temp_dir("reference-cache");
    let scene = builtin("chain-4").unwrap();
    let opts = ReferenceOptions::default();
    let first = Reference::obtain(&scene, 0.5, Some(&dir), &opts).unwrap();
    assert!(!first.from_cache);
    let again = Reference::obtain(&scene, 0.5, Some(&dir), &opts).unwrap();
    assert!(again.from_cache);
    assert_eq!(again.positions, first.positions, "cached bits differ");
    assert_eq!(again.check_difference, first.check_difference);
    // Another t_end or an edited scene never reuses it.
    assert!(
        !Reference::obtain(&scene, 0.25, Some(&dir), &opts)
            .unwrap()
            .from_cache
    );
    let mut edited = scene.try_clone().unwrap();
    edited.initial.x[4] += 1e-3;
    assert_ne!(scene_hash(&edited), scene_hash(&scene));
    let other = Reference::obtain(&edited, 0.5, Some(&dir), &opts).unwrap();
    assert!(!other.from_cache);
    assert_ne!(other.positions, first.positions);
}

#[test]
fn save_creates_the_missing_directory_and_obtain_caches_there() {
    let dir = temp_dir("reference-save");
    let scene = builtin("oscillator").unwrap();
    let opts = ReferenceOptions::default();
    let r = Reference::obtain(&scene, 1.0, None, &opts).unwrap();
    // Two levels that do not exist yet.
    let path = dir.join("a").join("b").join("reference.json");
    r.save(&path).unwrap();
    let back: Reference = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(back.positions, r.positions);
    assert_eq!(back.description, r.description);
    // A cache directory that does not exist: made on the first obtain, reused on the second.
    let cache = dir.join("new-cache");
    assert!(
        !Reference::obtain(&scene, 1.0, Some(&cache), &opts)
            .unwrap()
            .from_cache
    );
    assert!(
        Reference::obtain(&scene, 1.0, Some(&cache), &opts)
            .unwrap()
            .from_cache
    );
    // A directory that cannot be made (a file is in the way) is a typed error naming it.
    let blocker = dir.join("a-file");
    std::fs::write(&blocker, "not a directory").unwrap();
    match r.save(&blocker.join("reference.json")) {
        Err(PrecisionError::Io { path, .. }) => assert_eq!(path, blocker.display().to_string()),
        other => panic!("expected Io naming the directory, got {other:?}"),
    }
}

#[test]
fn position_error_is_the_largest_particle_distance() {
    let scene = builtin("chain-3").unwrap();
    let opts = ReferenceOptions {
        dt: Some(1e-3),
        tolerance: 1.0,
        ..ReferenceOptions::default()
    };
    let r = Reference::obtain(&scene, 0.1, None, &opts).unwrap();
    let mut p = r.positions.clone();
    assert_eq!(position_error(&r, &p), 0.0);
    p[3] += 3e-3; // particle 1: (3, 4) mm away
    p[4] += 4e-3;
    p[6] += 1e-3; // particle 2: 1 mm away
    assert!((position_error(&r, &p) - 5e-3).abs() < 1e-15);
    assert_eq!(position_error(&r, &p[..6]), f64::INFINITY);
}
