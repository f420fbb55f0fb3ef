use std::collections::HashSet;
use timestep_model::{DampedPair, Spring};
use timestep_scenes::{
    builtin, builtin_names, chain, cloth, ForceSpec, GeneratorOverrides, KnownAnswer, Scene,
};

const G: [f64; 3] = [0.0, -9.81, 0.0];

fn force_names(s: &Scene) -> Vec<&'static str> {
    s.system.force_list().iter().map(|f| f.name()).collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

#[test]
fn builtin_names_are_the_five_standard_scenes() {
    assert_eq!(
        builtin_names(),
        [
            "oscillator",
            "damped-oscillator",
            "pendulum",
            "chain-N",
            "cloth-N"
        ]
    );
    for name in [
        "oscillator",
        "damped-oscillator",
        "pendulum",
        "chain-5",
        "cloth-5",
    ] {
        assert_eq!(builtin(name).unwrap().name, name);
    }
}

#[test]
fn oscillator_is_one_particle_on_a_linear_spring() {
    let s = builtin("oscillator").unwrap();
    assert_eq!(s.system.particles().masses(), [f64::INFINITY, 1.0]);
    assert_eq!(s.system.particles().pinned(), [0]);
    assert_eq!(s.initial.x, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    assert_eq!(s.initial.v, [0.0; 6]);
    assert_eq!(s.initial.t, 0.0);
    assert_eq!(s.springs, [Spring::new(0, 1, 1.0, 0.0)]);
    assert_eq!(s.forces, [ForceSpec::Springs]);
    assert_eq!(force_names(&s), ["spring"]);
    assert_eq!((s.t_end, s.dt), (10.0, None));
    assert_eq!(s.known_answer, Some(KnownAnswer::Oscillator));
    assert_eq!(s.gravity(), None);
    assert!(close(s.system.total_energy(&s.initial), 0.5));
    assert!(close(s.energy_scale(), 0.5));
}

#[test]
fn damped_oscillator_adds_drag_of_one_tenth() {
    let s = builtin("damped-oscillator").unwrap();
    assert_eq!(s.system.particles().masses(), [f64::INFINITY, 1.0]);
    assert_eq!(s.initial.x, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    assert_eq!(s.springs, [Spring::new(0, 1, 1.0, 0.0)]);
    assert_eq!(s.forces, [ForceSpec::Springs, ForceSpec::Drag { c: 0.1 }]);
    assert_eq!(force_names(&s), ["spring", "drag"]);
    assert_eq!(s.t_end, 10.0);
    assert_eq!(s.known_answer, Some(KnownAnswer::DampedOscillator));
    // Drag acts on the free particle only: f = -0.1 v.
    let v = [0.0, 0.0, 0.0, 2.0, 0.0, 0.0];
    let mut f = [0.0; 6];
    s.system.forces_at(&s.initial.x, &v, 0.0, &mut f);
    assert!(close(f[3], -1.0 - 0.2), "f = {f:?}");
}

#[test]
fn pendulum_is_a_stiff_spring_under_gravity() {
    let s = builtin("pendulum").unwrap();
    assert_eq!(s.system.particles().masses(), [f64::INFINITY, 1.0]);
    assert_eq!(s.initial.x, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    assert_eq!(s.springs, [Spring::new(0, 1, 1e4, 1.0)]);
    assert_eq!(s.forces, [ForceSpec::Springs, ForceSpec::Gravity { g: G }]);
    assert_eq!(force_names(&s), ["spring", "gravity"]);
    assert_eq!(s.t_end, 5.0);
    assert_eq!(s.known_answer, None);
    assert_eq!(s.gravity(), Some(G));
    // At rest length: only the weight acts.
    let mut f = [0.0; 6];
    s.system.forces(&s.initial, &mut f);
    assert_eq!(&f[3..], [0.0, -9.81, 0.0]);
    // Energy scale: E0 = 0, weight 9.81 N times diagonal 1 m.
    assert!(close(s.energy_scale(), 9.81));
}

#[test]
fn chain_16_matches_its_definition() {
    let n = 16;
    let s = builtin("chain-16").unwrap();
    assert_eq!(s.particle_count(), n);
    assert_eq!(s.system.particles().pinned(), [0]);
    assert_eq!(s.free_dof(), 3 * (n - 1));
    for i in 0..n {
        assert_eq!(
            s.initial.position(i),
            [i as f64 / 15.0, 0.0, 0.0],
            "particle {i}"
        );
        if i > 0 {
            assert_eq!(s.system.particles().masses()[i], 1.0 / 16.0);
        }
    }
    assert_eq!(s.initial.v, vec![0.0; 3 * n]);
    assert_eq!(s.springs.len(), n - 1);
    for (idx, sp) in s.springs.iter().enumerate() {
        assert_eq!(*sp, Spring::new(idx, idx + 1, 5000.0, 1.0 / 15.0));
    }
    let dampers: Vec<DampedPair> = (0..n - 1).map(|i| DampedPair::new(i, i + 1, 0.5)).collect();
    assert_eq!(
        s.forces,
        [
            ForceSpec::DampedSprings(dampers),
            ForceSpec::Gravity { g: G }
        ]
    );
    assert_eq!(force_names(&s), ["damped-spring", "gravity"]);
    assert_eq!((s.t_end, s.known_answer), (2.0, None));
    // Weight 15/16 * 9.81 N over a 1 m diagonal.
    assert!(close(s.energy_scale(), 15.0 / 16.0 * 9.81));
}

#[test]
fn chain_2_is_the_smallest_chain() {
    let s = chain(2, &GeneratorOverrides::default()).unwrap();
    assert_eq!(s.initial.x, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
    assert_eq!(s.springs, [Spring::new(0, 1, 5000.0, 1.0)]);
    assert_eq!(s.system.particles().masses()[1], 0.5);
}

/// p = i + N j.
fn p(n: usize, i: usize, j: usize) -> usize {
    i + n * j
}

fn pair(s: &Spring) -> (usize, usize) {
    (s.i.min(s.j), s.i.max(s.j))
}

#[test]
fn cloth_spring_counts_follow_the_formulas() {
    for n in [3usize, 4, 5, 8, 16] {
        let s = cloth(n, &GeneratorOverrides::default()).unwrap();
        let h = 1.0 / (n - 1) as f64;
        let count = |l: f64| s.springs.iter().filter(|sp| sp.rest_length == l).count();
        assert_eq!(count(h), 2 * n * (n - 1), "structural, n = {n}");
        assert_eq!(
            count(h * 2f64.sqrt()),
            2 * (n - 1) * (n - 1),
            "shear, n = {n}"
        );
        assert_eq!(count(2.0 * h), 2 * n * (n - 2), "bend, n = {n}");
        assert_eq!(
            s.springs.len(),
            2 * n * (n - 1) + 2 * (n - 1) * (n - 1) + 2 * n * (n - 2)
        );
        let pairs: HashSet<_> = s.springs.iter().map(pair).collect();
        assert_eq!(pairs.len(), s.springs.len(), "duplicate pair, n = {n}");
        // Every spring starts at its rest length, so only gravity acts at first.
        for sp in &s.springs {
            let (a, b) = (s.initial.position(sp.i), s.initial.position(sp.j));
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            assert!(close(d, sp.rest_length), "spring {sp:?}: distance {d}");
            assert_eq!(sp.k, 5000.0);
        }
    }
}

#[test]
fn cloth_16_positions_masses_pins_and_springs() {
    let n = 16;
    let s = builtin("cloth-16").unwrap();
    let h = 1.0 / 15.0;
    assert_eq!(s.particle_count(), 256);
    assert_eq!(s.system.particles().pinned(), [0, 15]);
    for j in 0..n {
        for i in 0..n {
            let q = p(n, i, j);
            assert_eq!(s.initial.position(q), [i as f64 * h, 0.0, j as f64 * h]);
            if q != 0 && q != 15 {
                assert_eq!(s.system.particles().masses()[q], 1.0 / 256.0);
            }
        }
    }
    assert_eq!(s.initial.position(p(n, 5, 3)), [5.0 * h, 0.0, 3.0 * h]);
    assert_eq!(s.initial.v, vec![0.0; 3 * 256]);
    let rest = |a: usize, b: usize| {
        s.springs
            .iter()
            .find(|sp| pair(sp) == (a.min(b), a.max(b)))
            .map(|sp| sp.rest_length)
    };
    assert_eq!(rest(p(n, 0, 0), p(n, 1, 0)), Some(h));
    assert_eq!(rest(p(n, 7, 9), p(n, 7, 10)), Some(h));
    assert_eq!(rest(p(n, 0, 0), p(n, 1, 1)), Some(h * 2f64.sqrt()));
    assert_eq!(rest(p(n, 4, 2), p(n, 3, 3)), Some(h * 2f64.sqrt()));
    assert_eq!(rest(p(n, 0, 0), p(n, 2, 0)), Some(2.0 * h));
    assert_eq!(rest(p(n, 13, 1), p(n, 13, 3)), Some(2.0 * h));
    assert_eq!(rest(p(n, 0, 0), p(n, 2, 2)), None);
    assert_eq!(
        rest(p(n, 15, 0), p(n, 0, 1)),
        None,
        "no spring wraps around a row"
    );
    assert_eq!(s.t_end, 1.0);
    assert_eq!(force_names(&s), ["damped-spring", "gravity"]);
}

#[test]
fn cloth_damping_has_one_pair_per_spring() {
    let s = builtin("cloth-8").unwrap();
    // One damped-spring force: a damper on every spring's own pair.
    let dampers = s.system.force_list()[0].damper_coefficients();
    let expected: Vec<_> = s.springs.iter().map(|sp| (sp.i, sp.j, 0.5)).collect();
    assert_eq!(dampers, expected);
    let stiffness = s.system.force_list()[0].spring_stiffnesses();
    assert_eq!(stiffness.len(), s.springs.len());
}

#[test]
fn cloth_64_has_the_published_counts() {
    let s = builtin("cloth-64").unwrap();
    assert_eq!(s.particle_count(), 4096);
    assert_eq!(s.springs.len(), 23938);
    assert_eq!(s.free_dof(), 12282);
    assert_eq!(s.system.particles().pinned(), [0, 63]);
    assert_eq!(s.system.particles().masses()[1], 1.0 / 4096.0);
    // Initial forces: the weight of each free particle, nothing else.
    let mut f = vec![0.0; s.system.dof()];
    s.system.forces(&s.initial, &mut f);
    for q in 0..4096 {
        let w = if q == 0 || q == 63 {
            0.0
        } else {
            -9.81 / 4096.0
        };
        assert!(
            f[3 * q].abs() < 1e-9 && (f[3 * q + 1] - w).abs() < 1e-9,
            "particle {q}"
        );
    }
    // Energy scale: weight (4094/4096) 9.81 N times the diagonal sqrt(2) m.
    assert!(close(
        s.energy_scale(),
        4094.0 / 4096.0 * 9.81 * 2f64.sqrt()
    ));
}

#[test]
fn overrides_replace_the_defaults_and_drop_unused_forces() {
    let o = GeneratorOverrides {
        k: Some(100.0),
        c: Some(0.0),
        t_end: Some(3.0),
        gravity: Some([0.0, 0.0, 0.0]),
    };
    let s = chain(4, &o).unwrap();
    assert!(s.springs.iter().all(|sp| sp.k == 100.0));
    assert_eq!(s.forces, [ForceSpec::Springs]);
    assert_eq!(s.t_end, 3.0);
    assert_eq!(s.gravity(), None);
    assert!(
        s.energy_scale() < 1e-20,
        "no weight, springs at rest: {}",
        s.energy_scale()
    );

    let o = GeneratorOverrides {
        c: Some(2.0),
        gravity: Some([0.0, 0.0, -1.0]),
        ..Default::default()
    };
    let s = cloth(4, &o).unwrap();
    assert_eq!(s.gravity(), Some([0.0, 0.0, -1.0]));
    assert_eq!(s.t_end, 1.0);
    match &s.forces[0] {
        ForceSpec::DampedSprings(d) => assert!(d.iter().all(|p| p.c == 2.0)),
        other => panic!("expected damped springs, got {other:?}"),
    }
}

#[test]
fn try_clone_rebuilds_an_equal_system() {
    let s = builtin("cloth-5").unwrap();
    let c = s.try_clone().unwrap();
    assert_eq!(c.springs, s.springs);
    assert_eq!(c.forces, s.forces);
    let v: Vec<f64> = (0..s.system.dof()).map(|i| (i % 7) as f64 * 0.1).collect();
    let mut v = v;
    v[0..3].fill(0.0);
    v[12..15].fill(0.0);
    let (mut a, mut b) = (vec![0.0; v.len()], vec![0.0; v.len()]);
    s.system.forces_at(&s.initial.x, &v, 0.0, &mut a);
    c.system.forces_at(&c.initial.x, &v, 0.0, &mut b);
    assert_eq!(a, b);
}

#[test]
fn builtin_states_are_valid_for_their_systems() {
    for name in [
        "oscillator",
        "damped-oscillator",
        "pendulum",
        "chain-3",
        "cloth-3",
        "cloth-20",
    ] {
        let s = builtin(name).unwrap();
        s.system.validate_state(&s.initial).unwrap();
        assert!(s.system.is_passive(), "{name}");
    }
}

#[test]
fn cloth_faces_are_one_upward_quad_per_cell_sharing_each_inner_edge_once_each_way() {
    let n = 5;
    let s = builtin("cloth-5").unwrap();
    assert_eq!(s.faces.len(), (n - 1) * (n - 1));
    let mut directed_edges = std::collections::HashSet::new();
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let face = &s.faces[i + (n - 1) * j];
            // The four corners of cell (i, j), counter-clockwise seen from +y.
            let mut corners = face.clone();
            corners.sort_unstable();
            let mut cell = vec![
                p(n, i, j),
                p(n, i + 1, j),
                p(n, i, j + 1),
                p(n, i + 1, j + 1),
            ];
            cell.sort_unstable();
            assert_eq!(corners, cell, "face {face:?} of cell ({i}, {j})");
            // Newell's normal of the polygon: area h^2 along +y.
            let mut normal = [0.0; 3];
            for k in 0..face.len() {
                let (a, b) = (
                    s.initial.position(face[k]),
                    s.initial.position(face[(k + 1) % face.len()]),
                );
                normal[0] += (a[1] - b[1]) * (a[2] + b[2]);
                normal[1] += (a[2] - b[2]) * (a[0] + b[0]);
                normal[2] += (a[0] - b[0]) * (a[1] + b[1]);
            }
            let h = 1.0 / (n - 1) as f64;
            assert!(close(normal[1] / 2.0, h * h) && normal[0] == 0.0 && normal[2] == 0.0);
            for k in 0..face.len() {
                let edge = (face[k], face[(k + 1) % face.len()]);
                assert!(
                    directed_edges.insert(edge),
                    "edge {edge:?} twice the same way"
                );
            }
        }
    }
    // Consistent orientation: an edge used both ways is an inner edge; 2 (n-1) (n-2) of them.
    let inner = directed_edges
        .iter()
        .filter(|&&(a, b)| directed_edges.contains(&(b, a)))
        .count();
    assert_eq!(inner, 2 * 2 * (n - 1) * (n - 2));
    // Scenes without a surface have no faces.
    for name in ["oscillator", "pendulum", "chain-8"] {
        assert!(builtin(name).unwrap().faces.is_empty(), "{name}");
    }
}
