//! LinearSolver: LLT on SPD, LDLT/LU fallbacks, general LU, refactorization with reused symbolic.

use proptest::prelude::*;
use timestep_newton::{FactorizationKind, LinearSolver, MatrixKind, NewtonError, SparsePattern};

/// Symmetric matrix from lower-triangle triplets (i >= j) plus a diagonal; returns pattern and full values.
fn symmetric(n: usize, lower: &[(usize, usize, f64)], diag: &[f64]) -> (SparsePattern, Vec<f64>) {
    let mut entries: Vec<(usize, usize)> = (0..n).map(|i| (i, i)).collect();
    for &(i, j, _) in lower {
        entries.push((i, j));
        entries.push((j, i));
    }
    let p = SparsePattern::from_entries(n, &entries).unwrap();
    let mut v = vec![0.0; p.nnz()];
    for (i, &d) in diag.iter().enumerate() {
        v[p.slot(i, i).unwrap()] += d;
    }
    for &(i, j, a) in lower {
        if i == j {
            v[p.slot(i, i).unwrap()] += a;
        } else {
            v[p.slot(i, j).unwrap()] += a;
            v[p.slot(j, i).unwrap()] += a;
        }
    }
    (p, v)
}

/// Relative residual |A x - b| / |b|.
fn rel_residual(p: &SparsePattern, v: &[f64], x: &[f64], b: &[f64]) -> f64 {
    let mut ax = vec![0.0; b.len()];
    p.mul_vec(v, x, &mut ax);
    let num: f64 = ax
        .iter()
        .zip(b)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt();
    let den: f64 = b.iter().map(|b| b * b).sum::<f64>().sqrt();
    num / den.max(f64::MIN_POSITIVE)
}

fn solve(ls: &mut LinearSolver, b: &[f64]) -> Vec<f64> {
    let mut x = b.to_vec();
    ls.solve_in_place(&mut x).unwrap();
    x
}

/// 7-point Laplacian on an m^3 grid (SPD), shifted by `shift` on the diagonal.
fn laplacian_3d(m: usize, shift: f64) -> (SparsePattern, Vec<f64>) {
    let idx = |x: usize, y: usize, z: usize| x + m * (y + m * z);
    let n = m * m * m;
    let mut lower = Vec::new();
    for z in 0..m {
        for y in 0..m {
            for x in 0..m {
                let i = idx(x, y, z);
                if x > 0 {
                    lower.push((i, idx(x - 1, y, z), -1.0));
                }
                if y > 0 {
                    lower.push((i, idx(x, y - 1, z), -1.0));
                }
                if z > 0 {
                    lower.push((i, idx(x, y, z - 1), -1.0));
                }
            }
        }
    }
    symmetric(n, &lower, &vec![6.0 + shift; n])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Random sparse diagonally dominant SPD matrices: LLT is used and solves to a small residual.
    #[test]
    fn random_spd_solved_by_llt(
        n in 1usize..40,
        raw in prop::collection::vec((0usize..1000, 0usize..1000, -1.0f64..1.0), 0..120),
        rhs_seed in prop::collection::vec(-10.0f64..10.0, 40),
    ) {
        let lower: Vec<_> = raw.iter().map(|&(a, b, v)| {
            let (i, j) = (a % n, b % n);
            (i.max(j), i.min(j), v)
        }).collect();
        // Diagonal dominance: d_i = 1 + sum_j |a_ij| (off-diagonals counted in both triangles).
        let mut diag = vec![1.0; n];
        for &(i, j, v) in &lower {
            if i != j { diag[i] += v.abs(); diag[j] += v.abs(); } else { diag[i] += v.abs(); }
        }
        let (p, v) = symmetric(n, &lower, &diag);
        let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
        prop_assert_eq!(ls.factorize(&v).unwrap(), FactorizationKind::Llt);
        let b = &rhs_seed[..n];
        let x = solve(&mut ls, b);
        prop_assert!(rel_residual(&p, &v, &x, b) < 1e-12, "residual {}", rel_residual(&p, &v, &x, b));
        prop_assert_eq!(ls.stats().llt_failures, 0);
        prop_assert!(ls.factor_flops() >= n as f64);
    }

    /// Random non-symmetric matrices as General: LU recovers a known solution.
    #[test]
    fn random_general_solved_by_lu(
        n in 1usize..30,
        raw in prop::collection::vec((0usize..1000, 0usize..1000, -1.0f64..1.0), 0..100),
        x_true in prop::collection::vec(-5.0f64..5.0, 30),
    ) {
        let mut entries: Vec<_> = (0..n).map(|i| (i, i)).collect();
        entries.extend(raw.iter().map(|&(a, b, _)| (a % n, b % n)));
        let p = SparsePattern::from_entries(n, &entries).unwrap();
        let mut v = vec![0.0; p.nnz()];
        let mut rowsum = vec![1.0; n];
        for &(a, b, val) in &raw {
            let (i, j) = (a % n, b % n);
            v[p.slot(i, j).unwrap()] += val;
            rowsum[i] += val.abs();
        }
        for (i, s) in rowsum.iter().enumerate() { v[p.slot(i, i).unwrap()] += s; }
        let x_true = &x_true[..n];
        let mut b = vec![0.0; n];
        p.mul_vec(&v, x_true, &mut b);
        let mut ls = LinearSolver::new(&p, MatrixKind::General).unwrap();
        prop_assert_eq!(ls.factorize(&v).unwrap(), FactorizationKind::Lu);
        let x = solve(&mut ls, &b);
        for (xi, ti) in x.iter().zip(x_true) { prop_assert!((xi - ti).abs() < 1e-10 * (1.0 + ti.abs())); }
    }
}

#[test]
fn nonsymmetric_general_needs_pivoting() {
    // A = [[0, 2, 0], [1, 0, 3], [0, 4, 5]] (zero diagonal entry forces row pivoting), x = [1, 2, 3].
    let entries = [(1, 0), (0, 1), (2, 1), (1, 2), (2, 2), (0, 0)];
    let p = SparsePattern::from_entries(3, &entries).unwrap();
    let mut v = vec![0.0; p.nnz()];
    for &(i, j, a) in &[
        (0, 1, 2.0),
        (1, 0, 1.0),
        (1, 2, 3.0),
        (2, 1, 4.0),
        (2, 2, 5.0),
    ] {
        v[p.slot(i, j).unwrap()] = a;
    }
    let b = [4.0, 10.0, 23.0];
    let mut ls = LinearSolver::new(&p, MatrixKind::General).unwrap();
    assert_eq!(ls.factorize(&v).unwrap(), FactorizationKind::Lu);
    let x = solve(&mut ls, &b);
    for (xi, ti) in x.iter().zip([1.0, 2.0, 3.0]) {
        assert!((xi - ti).abs() < 1e-14, "{x:?}");
    }
}

#[test]
fn indefinite_symmetric_falls_back_to_ldlt_and_solves() {
    // Tridiagonal with alternating-sign diagonal: symmetric, indefinite, pivots far from zero.
    let n = 50;
    let lower: Vec<_> = (1..n).map(|i| (i, i - 1, 0.5)).collect();
    let diag: Vec<_> = (0..n)
        .map(|i| if i % 2 == 0 { 4.0 } else { -3.0 })
        .collect();
    let (p, v) = symmetric(n, &lower, &diag);
    let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
    assert_eq!(ls.factorize(&v).unwrap(), FactorizationKind::Ldlt);
    assert_eq!(ls.stats().llt_failures, 1);
    assert_eq!(
        ls.stats().symbolic_analyses,
        1,
        "LDLT reuses the Cholesky symbolic"
    );
    let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
    let x = solve(&mut ls, &b);
    assert!(rel_residual(&p, &v, &x, &b) < 1e-13);
}

#[test]
fn saddle_point_falls_back_to_lu_and_solves() {
    // [[0, 1], [1, 0]] blocks: LLT fails, LDLT hits a zero pivot, LU pivots.
    let n = 6;
    let lower: Vec<_> = (0..n / 2).map(|k| (2 * k + 1, 2 * k, 1.0)).collect();
    let mut lower = lower;
    lower.push((3, 0, 0.25));
    let (p, v) = symmetric(n, &lower, &vec![0.0; n]);
    let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
    assert_eq!(ls.stats().symbolic_analyses, 1);
    assert_eq!(ls.factorize(&v).unwrap(), FactorizationKind::Lu);
    let s = ls.stats().clone();
    assert_eq!(
        (s.llt_failures, s.ldlt_failures, s.lu_factorizations),
        (1, 1, 1)
    );
    assert_eq!(
        s.symbolic_analyses, 2,
        "LU symbolic built lazily at the first fallback"
    );
    let b = [1.0, -2.0, 3.0, 0.5, -1.0, 2.0];
    let x = solve(&mut ls, &b);
    assert!(rel_residual(&p, &v, &x, &b) < 1e-14);
    // Second fallback reuses the LU symbolic.
    ls.factorize(&v).unwrap();
    assert_eq!(ls.stats().symbolic_analyses, 2);
}

#[test]
fn refactorize_many_times_reuses_symbolic() {
    for (m, expect_supernodal) in [(4usize, false), (12, true)] {
        let (p, v0) = laplacian_3d(m, 0.0);
        let n = p.dim();
        let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
        assert_eq!(
            ls.cholesky_is_supernodal(),
            Some(expect_supernodal),
            "m = {m}"
        );
        let b: Vec<f64> = (0..n).map(|i| ((i * 7) % 11) as f64 - 5.0).collect();
        for k in 0..40 {
            // Scale and shift the values: same pattern, different numbers each time.
            let s = 1.0 + 0.1 * k as f64;
            let v: Vec<f64> = p
                .row_idx()
                .iter()
                .zip(&v0)
                .enumerate()
                .map(|(slot, (_, &a))| {
                    let diag = p.row_idx()[slot] == col_of(&p, slot);
                    if diag {
                        s * a + k as f64
                    } else {
                        s * a
                    }
                })
                .collect();
            assert_eq!(ls.factorize(&v).unwrap(), FactorizationKind::Llt);
            let x = solve(&mut ls, &b);
            assert!(rel_residual(&p, &v, &x, &b) < 1e-12, "k = {k}");
        }
        let s = ls.stats();
        assert_eq!(s.symbolic_analyses, 1);
        assert_eq!(s.factorizations, 40);
        assert_eq!(s.solves, 40);
        assert_eq!(s.llt_failures, 0);
    }
}

#[test]
fn supernodal_indefinite_falls_back() {
    // Shifted 3D Laplacian: eigenvalues in (0, 12) shifted by -3 -> indefinite, supernodal LDLT.
    let (p, v) = laplacian_3d(12, -3.3);
    let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
    assert_eq!(ls.cholesky_is_supernodal(), Some(true));
    let kind = ls.factorize(&v).unwrap();
    assert_ne!(kind, FactorizationKind::Llt);
    let b: Vec<f64> = (0..p.dim()).map(|i| (i as f64 * 0.37).cos()).collect();
    let x = solve(&mut ls, &b);
    assert!(rel_residual(&p, &v, &x, &b) < 1e-9, "{kind:?}");
}

fn col_of(p: &SparsePattern, slot: usize) -> usize {
    p.col_ptr().partition_point(|&c| c <= slot) - 1
}

#[test]
fn zero_row_is_singular_for_both_kinds() {
    // General: row 1 of the matrix is zero.
    let entries = [(0, 0), (1, 1), (0, 1), (1, 0), (2, 2)];
    let p = SparsePattern::from_entries(3, &entries).unwrap();
    let mut v = vec![0.0; p.nnz()];
    v[p.slot(0, 0).unwrap()] = 1.0;
    v[p.slot(0, 1).unwrap()] = 2.0;
    v[p.slot(2, 2).unwrap()] = 3.0;
    let mut ls = LinearSolver::new(&p, MatrixKind::General).unwrap();
    assert!(matches!(
        ls.factorize(&v),
        Err(NewtonError::SingularJacobian { .. })
    ));
    assert_eq!(ls.last_factorization(), None);
    assert_eq!(
        ls.solve_in_place(&mut [1.0; 3]),
        Err(NewtonError::NotFactorized)
    );

    // Symmetric: row and column 1 zero -> LLT, LDLT and LU all fail.
    let mut v = vec![0.0; p.nnz()];
    v[p.slot(0, 0).unwrap()] = 1.0;
    v[p.slot(2, 2).unwrap()] = 3.0;
    let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
    assert!(matches!(
        ls.factorize(&v),
        Err(NewtonError::SingularJacobian { .. })
    ));
    assert_eq!(ls.stats().llt_failures, 1);
    assert_eq!(ls.stats().ldlt_failures, 1);
    assert_eq!(ls.stats().failed_factorizations, 1);
}

#[test]
fn non_finite_values_rejected() {
    let p = SparsePattern::from_entries(2, &[(0, 0), (1, 1)]).unwrap();
    for kind in [MatrixKind::General, MatrixKind::SymmetricPositiveDefinite] {
        let mut ls = LinearSolver::new(&p, kind).unwrap();
        assert_eq!(
            ls.factorize(&[1.0, f64::NAN]),
            Err(NewtonError::NonFiniteJacobian { iter: 0 })
        );
        assert_eq!(
            ls.factorize(&[f64::INFINITY, 1.0]),
            Err(NewtonError::NonFiniteJacobian { iter: 0 })
        );
    }
}

#[test]
fn after_an_indefinite_matrix_spd_factorizations_start_at_ldlt() {
    // [[1, 2], [2, 1]] is indefinite: LL^T fails once, LDL^T solves it; the next
    // factorization (even of an SPD matrix) goes straight to LDL^T until `prefer_llt`.
    let pattern = SparsePattern::from_entries(2, &[(0, 0), (1, 0), (0, 1), (1, 1)]).unwrap();
    let mut solver = LinearSolver::new(&pattern, MatrixKind::SymmetricPositiveDefinite).unwrap();
    assert_eq!(
        solver.factorize(&[1.0, 2.0, 2.0, 1.0]).unwrap(),
        FactorizationKind::Ldlt
    );
    assert_eq!(solver.stats().llt_failures, 1);
    assert_eq!(
        solver.factorize(&[4.0, 1.0, 1.0, 3.0]).unwrap(),
        FactorizationKind::Ldlt
    );
    assert_eq!(solver.stats().llt_failures, 1);
    let mut rhs = [1.0, 2.0];
    solver.solve_in_place(&mut rhs).unwrap();
    // [[4, 1], [1, 3]] x = (1, 2): x = (1/11, 7/11).
    assert!((rhs[0] - 1.0 / 11.0).abs() < 1e-15 && (rhs[1] - 7.0 / 11.0).abs() < 1e-15);
    solver.prefer_llt();
    assert_eq!(
        solver.factorize(&[4.0, 1.0, 1.0, 3.0]).unwrap(),
        FactorizationKind::Llt
    );
}
