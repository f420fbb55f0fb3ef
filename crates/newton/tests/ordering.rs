//! Fill-reducing orderings: a custom permutation and geometric nested dissection reach the
//! Cholesky analysis (flops change, solutions do not), bad orderings are typed errors.

use timestep_newton::{
    FactorizationKind, LinearSolver, MatrixKind, NewtonError, Ordering, SparsePattern,
};

include!("common/cloth_matrix.rs");

/// One point per unknown of `cloth_matrix(m)`: node `x + m y` at `(x, y, 0)`.
fn grid_coords(m: usize) -> Vec<[f64; 3]> {
    (0..3 * m * m)
        .map(|i| {
            let node = i / 3;
            [(node % m) as f64, (node / m) as f64, 0.0]
        })
        .collect()
}

fn solve(p: &SparsePattern, v: &[f64], ordering: &Ordering) -> (Vec<f64>, f64) {
    let kind = MatrixKind::SymmetricPositiveDefinite;
    let mut ls = LinearSolver::with_ordering(p, kind, ordering).unwrap();
    assert_eq!(ls.factorize(v).unwrap(), FactorizationKind::Llt);
    let mut x: Vec<f64> = (0..p.dim()).map(|i| (i % 7) as f64 - 3.0).collect();
    ls.solve_in_place(&mut x).unwrap();
    (x, ls.cholesky_flops().unwrap())
}

#[test]
fn nested_dissection_beats_the_natural_order_and_solves_the_same_system() {
    for m in [16, 32] {
        let (p, v) = cloth_matrix(m, 0.0);
        let n = p.dim();
        let (x_amd, f_amd) = solve(&p, &v, &Ordering::Amd);
        let (x_nd, f_nd) = solve(&p, &v, &Ordering::NestedDissection(grid_coords(m)));
        let (x_nat, f_nat) = solve(&p, &v, &Ordering::Custom((0..n).collect()));
        // Natural order is a band of half-width ~ 6 m: about n (6m)^2 flops; dissection is
        // O(n^1.5) (George 1973), AMD comparable.
        assert!(
            f_nd < 0.8 * f_nat,
            "m={m}: ND {f_nd:e} vs natural {f_nat:e}"
        );
        eprintln!("cloth_matrix({m}): flops AMD {f_amd:.3e}, ND {f_nd:.3e}, natural {f_nat:.3e}");
        for x in [&x_nd, &x_nat] {
            let d = x
                .iter()
                .zip(&x_amd)
                .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
            assert!(d < 1e-12, "m={m}: solutions differ by {d:e}");
        }
    }
}

#[test]
fn bad_orderings_are_typed_errors() {
    let (p, _) = cloth_matrix(4, 0.0);
    let n = p.dim();
    let kind = MatrixKind::SymmetricPositiveDefinite;
    let err = |o: Ordering| LinearSolver::with_ordering(&p, kind, &o).unwrap_err();
    assert!(matches!(
        err(Ordering::Custom(vec![0; n - 1])),
        NewtonError::DimensionMismatch { expected, found, .. } if expected == n && found == n - 1
    ));
    let mut repeated: Vec<usize> = (0..n).collect();
    repeated[5] = 4;
    assert_eq!(
        err(Ordering::Custom(repeated)),
        NewtonError::InvalidOrdering {
            index: 5,
            detail: "entry out of range or repeated: not a permutation"
        }
    );
    let mut coords = grid_coords(4);
    coords[7][1] = f64::NAN;
    assert!(matches!(
        err(Ordering::NestedDissection(coords)),
        NewtonError::InvalidOrdering { index: 7, .. }
    ));
}
