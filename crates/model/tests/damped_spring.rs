//! The fused damped-spring force against the two forces it replaces (a `SpringForce` and a
//! `SpringDamping` on the same pairs): forces, energies, damping power and Jacobian blocks to
//! round-off, the blocks against finite differences, the bits its own contracts promise.
use proptest::prelude::*;
use timestep_model::*;

const N: usize = 4;

fn snapshot<'a>(x: &'a [f64], v: &'a [f64], mass: &'a [f64]) -> Snapshot<'a> {
    Snapshot { x, v, t: 0.0, mass }
}

/// Random damped springs on the six pairs of four particles (some undamped, some with rest
/// length 0, some of k = 0), with positions keeping every pair at least 0.2 m apart.
fn damped_springs() -> impl Strategy<Value = (Vec<DampedSpring>, Vec<f64>, Vec<f64>)> {
    let spring = (
        any::<bool>(),
        0.0f64..200.0,
        prop_oneof![Just(0.0), 0.1f64..2.0],
        prop_oneof![Just(0.0), 0.0f64..5.0],
        any::<bool>(),
    );
    (
        prop::collection::vec(spring, 6),
        prop::collection::vec(-1.0f64..1.0, 3 * N),
        prop::collection::vec(-2.0f64..2.0, 3 * N),
    )
        .prop_filter("particles too close", |(_, x, _)| {
            (0..N).all(|i| {
                (0..i).all(|j| {
                    let d: f64 = (0..3).map(|k| (x[3 * i + k] - x[3 * j + k]).powi(2)).sum();
                    d.sqrt() > 0.2
                })
            })
        })
        .prop_map(|(params, x, v)| {
            let pairs = [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2), (3, 1)];
            let springs = pairs
                .iter()
                .zip(params)
                .filter(|(_, (keep, ..))| *keep)
                .map(|(&(i, j), (_, k, l, c, flip))| {
                    let (i, j) = if flip { (j, i) } else { (i, j) };
                    DampedSpring::new(i, j, k, l, c)
                })
                .collect();
            (springs, x, v)
        })
}

/// The two forces the fused one replaces: its springs, then its dampers.
fn separate(fused: &DampedSpringForce) -> (SpringForce, SpringDamping) {
    (
        SpringForce::new(fused.spring_list()),
        SpringDamping::new(fused.damper_list()),
    )
}

/// Largest |a - b| relative to max(1, largest |b|).
fn gap(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

fn dense(n: usize, report: impl FnOnce(&mut DenseJacobian)) -> DenseJacobian {
    let mut j = DenseJacobian::zeros(n);
    report(&mut j);
    j
}

/// Records the sequence of pairs and blocks a force reports.
#[derive(Default, PartialEq, Debug)]
struct Sequence(Vec<(Wrt, usize, usize, bool)>);

impl JacobianSink for Sequence {
    fn add_block(&mut self, wrt: Wrt, i: usize, j: usize, _block: &Matrix3<f64>) {
        self.0.push((wrt, i, j, false));
    }
    fn add_pair(&mut self, wrt: Wrt, i: usize, j: usize, _block: &Matrix3<f64>) {
        self.0.push((wrt, i, j, true));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn the_fused_force_is_the_two_forces_to_round_off((springs, x, v) in damped_springs()) {
        let mass = [1.0, 0.5, 2.0, 1.5];
        let s = snapshot(&x, &v, &mass);
        let fused = DampedSpringForce::new(springs);
        let (spring, damping) = separate(&fused);

        // Forces, energy and power in one pass against the two forces.
        let mut f = vec![0.0; 3 * N];
        let (u, power) = fused.add_forces_potential_and_power(&s, &mut f);
        let mut f2 = vec![0.0; 3 * N];
        let u2 = spring.add_forces_and_potential(&s, &mut f2);
        let (_, power2) = damping.add_forces_potential_and_power(&s, &mut f2);
        prop_assert!(gap(&f, &f2) < 1e-13, "forces: {:e}", gap(&f, &f2));
        // The energy has the springs' bits; the power matches to round-off.
        prop_assert_eq!(u.to_bits(), u2.to_bits());
        prop_assert_eq!(u.to_bits(), fused.potential_energy(&s).to_bits());
        let (power, power2) = (power.unwrap(), power2.unwrap());
        prop_assert!((power - power2).abs() <= 1e-13 * power2.abs().max(1.0), "{power} {power2}");
        let fv: f64 = f2.iter().zip(&v).map(|(a, b)| a * b).sum::<f64>();
        let mut fs = vec![0.0; 3 * N];
        spring.add_forces(&s, &mut fs);
        let spring_power: f64 = fs.iter().zip(&v).map(|(a, b)| a * b).sum();
        prop_assert!((fv - spring_power - power).abs() <= 1e-12 * fv.abs().max(1.0));
        prop_assert_eq!(fused.dissipation(&s).to_bits(), damping.dissipation(&s).to_bits());

        // The one-pass variants keep the forces' bits.
        let mut f_only = vec![0.0; 3 * N];
        fused.add_forces(&s, &mut f_only);
        let mut f_and_u = vec![0.0; 3 * N];
        let u_only = fused.add_forces_and_potential(&s, &mut f_and_u);
        prop_assert_eq!(&f_only, &f);
        prop_assert_eq!(&f_and_u, &f);
        prop_assert_eq!(u_only.to_bits(), u.to_bits());

        // The damping part alone: the bits of `SpringDamping`.
        let (mut fd, mut fd2) = (vec![0.0; 3 * N], vec![0.0; 3 * N]);
        fused.add_damping_forces(&s, &mut fd);
        damping.add_forces(&s, &mut fd2);
        prop_assert_eq!(&fd, &fd2);
        let jd = dense(N, |j| fused.add_damping_jacobian(&s, j));
        let jd2 = dense(N, |j| damping.add_jacobian(&s, j));
        prop_assert_eq!(jd, jd2);

        // Exact and definite Jacobian blocks against the two forces'.
        let j = dense(N, |j| fused.add_jacobian(&s, j));
        let j2 = dense(N, |j| {
            spring.add_jacobian(&s, j);
            damping.add_jacobian(&s, j);
        });
        prop_assert!(gap(&j.dfdx, &j2.dfdx) < 1e-13 && gap(&j.dfdv, &j2.dfdv) < 1e-13);
        let d = dense(N, |j| fused.add_definite_jacobian(&s, j));
        let d2 = dense(N, |j| {
            spring.add_definite_jacobian(&s, j);
            damping.add_definite_jacobian(&s, j);
        });
        prop_assert!(gap(&d.dfdx, &d2.dfdx) < 1e-13 && gap(&d.dfdv, &d2.dfdv) < 1e-13);

        // And against central differences of its own forces.
        let check = check_force_jacobian(&fused, &s, 1e-6);
        prop_assert!(check.max_error() < 1e-6, "{:?}", check);

        // The sequence of blocks is the same at another state, in both Jacobians.
        let (x1, v1): (Vec<f64>, Vec<f64>) =
            (x.iter().map(|a| 0.5 * a + 0.1).collect(), v.iter().map(|a| -a).collect());
        let s1 = snapshot(&x1, &v1, &mass);
        let seq = |s: &Snapshot, definite: bool| {
            let mut q = Sequence::default();
            if definite { fused.add_definite_jacobian(s, &mut q) } else { fused.add_jacobian(s, &mut q) }
            q
        };
        prop_assert_eq!(seq(&s, false), seq(&s1, false));
        prop_assert_eq!(seq(&s, true), seq(&s1, true));
        prop_assert_eq!(seq(&s, false), seq(&s, true));
    }
}

#[test]
fn degenerate_pairs_are_what_the_two_forces_give() {
    // Coincident ends: the linear spring's -k d (zero here) and -k I, no damping; a spring
    // with rest length: no force, zero blocks; the energy is still k/2 L^2.
    let x = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0];
    let v = [0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 0.0, 1.0, 0.0];
    let mass = [1.0; 3];
    let s = snapshot(&x, &v, &mass);
    for rest in [0.0, 0.5] {
        let fused = DampedSpringForce::new(vec![
            DampedSpring::new(0, 1, 10.0, rest, 2.0),
            DampedSpring::new(1, 2, 10.0, 1.0, 0.0),
        ]);
        let (spring, damping) = separate(&fused);
        let mut f = vec![0.0; 9];
        let (u, power) = fused.add_forces_potential_and_power(&s, &mut f);
        let mut f2 = vec![0.0; 9];
        let u2 = spring.add_forces_and_potential(&s, &mut f2);
        let (_, power2) = damping.add_forces_potential_and_power(&s, &mut f2);
        assert_eq!(f, f2, "rest {rest}");
        assert!(f.iter().all(|a| a.is_finite()));
        assert_eq!((u, power), (u2, power2));
        let j = dense(3, |j| fused.add_jacobian(&s, j));
        let j2 = dense(3, |j| {
            spring.add_jacobian(&s, j);
            damping.add_jacobian(&s, j);
        });
        assert_eq!(j, j2, "rest {rest}");
        let d = dense(3, |j| fused.add_definite_jacobian(&s, j));
        let d2 = dense(3, |j| {
            spring.add_definite_jacobian(&s, j);
            damping.add_definite_jacobian(&s, j);
        });
        assert_eq!(d, d2, "rest {rest}");
    }
}

#[test]
fn fuse_takes_dampers_on_their_own_springs_in_order() {
    let springs = [
        Spring::new(0, 1, 10.0, 1.0),
        Spring::new(1, 2, 20.0, 1.0),
        Spring::new(2, 3, 30.0, 1.0),
    ];
    // Either order of the ends; a spring without damper gets c = 0.
    let fused = DampedSpringForce::fuse(
        &springs,
        &[DampedPair::new(1, 0, 0.5), DampedPair::new(2, 3, 1.5)],
    )
    .expect("on the springs");
    let c: Vec<f64> = fused.springs.iter().map(|s| s.c).collect();
    assert_eq!(c, [0.5, 0.0, 1.5]);
    assert_eq!(fused.spring_list(), springs);
    assert_eq!(
        fused.kind(),
        ForceKind::DampedSprings {
            springs: springs.to_vec(),
            dampers: vec![DampedPair::new(0, 1, 0.5), DampedPair::new(2, 3, 1.5)],
        }
    );
    assert_eq!(
        fused.damper_coefficients(),
        [(0, 1, 0.5), (2, 3, 1.5)],
        "for stability analysis"
    );
    assert_eq!(fused.spring_stiffnesses().len(), 3);
    assert!(fused.depends_on_velocity() && !fused.jacobian_is_symmetric());
    assert!(!fused.is_variational());
    // Off the springs, two on one spring, or out of order: not fused.
    for dampers in [
        vec![DampedPair::new(0, 2, 0.5)],
        vec![DampedPair::new(0, 1, 0.5), DampedPair::new(1, 0, 0.5)],
        vec![DampedPair::new(2, 3, 0.5), DampedPair::new(0, 1, 0.5)],
    ] {
        assert!(DampedSpringForce::fuse(&springs, &dampers).is_none());
    }
    // Without dampers: springs alone, symmetric and variational as a spring force.
    let undamped = DampedSpringForce::fuse(&springs, &[]).unwrap();
    assert!(!undamped.depends_on_velocity() && undamped.jacobian_is_symmetric());
    assert!(undamped.is_variational());
}

#[test]
fn bad_damped_springs_are_the_two_forces_errors() {
    let bad = |s: DampedSpring| DampedSpringForce::new(vec![s]).validate(3).unwrap_err();
    let spring = |s: DampedSpring| SpringForce::new(vec![s.spring]).validate(3).unwrap_err();
    for s in [
        DampedSpring::new(0, 3, 1.0, 1.0, 0.5),
        DampedSpring::new(1, 1, 1.0, 1.0, 0.5),
        DampedSpring::new(0, 1, -1.0, 1.0, 0.5),
        DampedSpring::new(0, 1, 1.0, f64::NAN, 0.5),
    ] {
        assert_eq!(bad(s).to_string(), spring(s).to_string());
    }
    let damper = SpringDamping::new(vec![DampedPair::new(0, 1, -0.5)])
        .validate(3)
        .unwrap_err();
    assert_eq!(bad(DampedSpring::new(0, 1, 1.0, 1.0, -0.5)), damper);
    assert_eq!(
        damper.to_string(),
        "damper 0: c (kg/s) must be a finite number >= 0, got -0.5"
    );
    let x = [0.0; 9];
    let e = DampedSpringForce::new(vec![DampedSpring::new(0, 1, 1.0, 1.0, 0.5)])
        .validate_positions(&x)
        .unwrap_err();
    assert!(matches!(e, ModelError::CoincidentEnds { index: 0, .. }));
}
