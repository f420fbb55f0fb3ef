//! Mixed precision (`f32` factor + `f64` iterative refinement) and the factor-preconditioned
//! iterations (`solve_preconditioned`): residual tolerance, `f64` fallback on ill-conditioned
//! matrices, CG in one iteration with a factor of the same matrix, fallbacks on indefinite ones,
//! and the componentwise stop on badly scaled matrices (the stability probe's).

#![allow(clippy::needless_range_loop)] // index loops over CSC columns read clearer here
use timestep_newton::{
    FactorPrecision, FactorizationKind, LinearSolver, MatrixKind, NewtonError, SparsePattern,
    MIXED_BACKWARD_ERROR_TARGET, MIXED_BACKWARD_ERROR_TOL,
};

include!("common/cloth_matrix.rs");

/// Normwise backward error `|b - A x|_inf / (|A|_inf |x|_inf + |b|_inf)` (full values).
fn backward_error(p: &SparsePattern, v: &[f64], x: &[f64], b: &[f64]) -> f64 {
    let n = p.dim();
    let mut ax = vec![0.0; n];
    p.mul_vec(v, x, &mut ax);
    let r = ax
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let mut row = vec![0.0f64; n];
    for j in 0..n {
        for s in p.col_ptr()[j]..p.col_ptr()[j + 1] {
            row[p.row_idx()[s]] += v[s].abs();
        }
    }
    let inf = |y: &[f64]| y.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    r / (inf(&row) * inf(x) + inf(b))
}

/// Componentwise (Oettli-Prager) backward error `max_i |b - A x|_i / (|A| |x| + |b|)_i`
/// (full values; a row with a zero denominator has a zero residual and counts 0).
fn omega(p: &SparsePattern, v: &[f64], x: &[f64], b: &[f64]) -> f64 {
    let mut r = b.to_vec();
    let mut s: Vec<f64> = b.iter().map(|a| a.abs()).collect();
    for j in 0..p.dim() {
        for k in p.col_ptr()[j]..p.col_ptr()[j + 1] {
            let i = p.row_idx()[k];
            r[i] -= v[k] * x[j];
            s[i] += (v[k] * x[j]).abs();
        }
    }
    r.iter()
        .zip(&s)
        .map(|(r, s)| if *s == 0.0 { 0.0 } else { r.abs() / s })
        .fold(0.0, f64::max)
}

fn rhs(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| ((i * 37) % 101) as f64 / 50.0 - 1.0)
        .collect()
}

/// The cloth matrix with its diagonal lowered to `row sum + delta`: SPD, condition number
/// growing like `1 / delta` (the stiff-spring regime of `M + h^2 K`).
fn conditioned_cloth(m: usize, delta: f64) -> (SparsePattern, Vec<f64>) {
    let (p, mut v) = cloth_matrix(m, 0.0);
    for j in 0..p.dim() {
        let d = p.slot(j, j).unwrap();
        v[d] = v[d] - 1.0 + delta;
    }
    (p, v)
}

#[test]
fn mixed_meets_the_f64_residual_tolerance_on_cloth_matrices() {
    let cases = [
        (16, 1.0, false),
        (32, 1e-2, false),
        (16, 1e-2, true),
        (32, 1e-3, true),
    ];
    for (m, delta, laplacian) in cases {
        let (p, v) = if laplacian {
            laplacian_cloth(m, delta)
        } else {
            conditioned_cloth(m, delta)
        };
        let b = rhs(p.dim());
        let kind = MatrixKind::SymmetricPositiveDefinite;
        let mut direct = LinearSolver::new(&p, kind).unwrap();
        direct.factorize(&v).unwrap();
        let mut x64 = b.clone();
        direct.solve_in_place(&mut x64).unwrap();
        let e64 = omega(&p, &v, &x64, &b);
        assert!(
            e64 <= MIXED_BACKWARD_ERROR_TOL,
            "f64 m={m} delta={delta}: {e64:e}"
        );

        let mut mixed = LinearSolver::new(&p, kind).unwrap();
        mixed.set_precision(FactorPrecision::Mixed);
        assert_eq!(mixed.factorize(&v).unwrap(), FactorizationKind::Llt);
        assert!(mixed.factor_is_f32());
        let mut x = b.clone();
        mixed.solve_in_place(&mut x).unwrap();
        let e = omega(&p, &v, &x, &b);
        // docs/newton.md: "an accepted mixed solution has the f64 solve's componentwise
        // backward error or better" (so also MIXED_BACKWARD_ERROR_TOL, checked below).
        assert!(
            e <= e64,
            "m={m} delta={delta}: mixed {e:e} above f64 {e64:e}"
        );
        assert!(
            e <= MIXED_BACKWARD_ERROR_TOL,
            "mixed m={m} delta={delta}: {e:e}"
        );
        // The normwise backward error is at most the componentwise one.
        assert!(backward_error(&p, &v, &x, &b) <= e);
        let s = mixed.stats();
        assert_eq!((s.mixed_factorizations, s.f64_fallbacks), (1, 0));
        assert!(
            (1..=4).contains(&s.linear_iterations),
            "m={m} delta={delta}: {} refinement steps",
            s.linear_iterations
        );
        // The f32 factor is a different factor: not the same bits as the f64 solve.
        assert!(x.iter().zip(&x64).any(|(a, b)| a != b));
    }
}

/// A graph Laplacian on the cloth stencil (off-diagonals `-|a_ij|`, diagonal their row sum)
/// plus `delta I`: SPD with the constant vector's eigenvalue exactly `delta`, so
/// `cond ~ 2 |A|_inf / delta`.
fn laplacian_cloth(m: usize, delta: f64) -> (SparsePattern, Vec<f64>) {
    let (p, mut v) = cloth_matrix(m, 0.0);
    let mut row = vec![0.0; p.dim()];
    for j in 0..p.dim() {
        for s in p.col_ptr()[j]..p.col_ptr()[j + 1] {
            if p.row_idx()[s] != j {
                v[s] = -v[s].abs();
                row[j] += v[s].abs();
            }
        }
    }
    for (j, r) in row.iter().enumerate() {
        v[p.slot(j, j).unwrap()] = r + delta;
    }
    (p, v)
}

/// Factor `laplacian_cloth(16, delta)` with mixed precision and solve once: the solver (for
/// later solves), the matrix, the right-hand side and the solution.
fn mixed_solve_laplacian(
    delta: f64,
) -> (LinearSolver, SparsePattern, Vec<f64>, Vec<f64>, Vec<f64>) {
    let (p, v) = laplacian_cloth(16, delta);
    let b = rhs(p.dim());
    let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
    ls.set_precision(FactorPrecision::Mixed);
    ls.factorize(&v).unwrap();
    let mut x = b.clone();
    ls.solve_in_place(&mut x).unwrap();
    (ls, p, v, b, x)
}

#[test]
fn ill_conditioned_matrix_takes_the_counted_f64_fallback() {
    // cond ~ 1e9 > 1 / eps_f32: the f32 factor exists but refinement cannot contract.
    let (mut ls, p, v, b, x) = mixed_solve_laplacian(1e-7);
    let s = ls.stats().clone();
    assert_eq!((s.mixed_factorizations, s.f64_fallbacks), (1, 1), "{s:?}");
    assert!(!ls.factor_is_f32());
    let e = omega(&p, &v, &x, &b);
    assert!(e <= MIXED_BACKWARD_ERROR_TOL, "{e:e}");
    // The fallback factor serves later solves directly (no further fallback or refinement).
    let mut y = b.clone();
    ls.solve_in_place(&mut y).unwrap();
    assert_eq!(x, y);
    assert_eq!(ls.stats().f64_fallbacks, 1);
    assert_eq!(ls.stats().linear_iterations, s.linear_iterations);

    // cond ~ 1e10: the f32 factorization itself fails (a non-positive pivot); same fallback.
    let (ls, p, v, b, x) = mixed_solve_laplacian(1e-8);
    let s = ls.stats().clone();
    assert_eq!((s.mixed_factorizations, s.f64_fallbacks), (0, 1), "{s:?}");
    assert!(omega(&p, &v, &x, &b) <= MIXED_BACKWARD_ERROR_TOL);
}

#[test]
fn matrix_outside_the_f32_range_falls_back_at_factorize() {
    let (p, v) = conditioned_cloth(8, 1.0);
    let big: Vec<f64> = v.iter().map(|a| a * 1e38).collect();
    let b = rhs(p.dim());
    let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
    ls.set_precision(FactorPrecision::Mixed);
    assert_eq!(ls.factorize(&big).unwrap(), FactorizationKind::Llt);
    assert!(!ls.factor_is_f32());
    assert_eq!(
        (ls.stats().mixed_factorizations, ls.stats().f64_fallbacks),
        (0, 1)
    );
    let mut x = b.clone();
    ls.solve_in_place(&mut x).unwrap();
    assert!(omega(&p, &big, &x, &b) <= MIXED_BACKWARD_ERROR_TOL);
}

#[test]
fn cg_with_a_factor_of_the_same_matrix_converges_in_one_iteration() {
    let (p, v) = conditioned_cloth(16, 1e-3);
    let b = rhs(p.dim());
    let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
    ls.factorize(&v).unwrap();
    let mut x = b.clone();
    assert_eq!(ls.solve_preconditioned(&v, &mut x, 1e-10, 50), Ok(1));
    assert!(backward_error(&p, &v, &x, &b) < 1e-14);
    assert_eq!(ls.stats().linear_iterations, 1);
}

#[test]
fn cg_with_a_stale_factor_converges_and_reports_non_convergence() {
    let (p, v0) = conditioned_cloth(16, 1e-2);
    // Another matrix of the same pattern: off-diagonals scaled by 0.7 (a later step's matrix).
    let v1: Vec<f64> = (0..p.dim())
        .flat_map(|j| (p.col_ptr()[j]..p.col_ptr()[j + 1]).map(move |s| (j, s)))
        .map(|(j, s)| {
            if p.row_idx()[s] == j {
                v0[s]
            } else {
                0.7 * v0[s]
            }
        })
        .collect();
    let b = rhs(p.dim());
    let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
    ls.factorize(&v0).unwrap();
    let mut x = b.clone();
    let iters = ls.solve_preconditioned(&v1, &mut x, 1e-12, 200).unwrap();
    assert!(iters > 1, "{iters}");
    assert!(backward_error(&p, &v1, &x, &b) < 1e-12);
    let mut y = b.clone();
    assert!(matches!(
        ls.solve_preconditioned(&v1, &mut y, 1e-12, 1),
        Err(NewtonError::LinearNotConverged { iters: 1, .. })
    ));
}

#[test]
fn mixed_reads_only_the_lower_triangle() {
    let (p, v) = conditioned_cloth(8, 1e-2);
    let mut garbage = v.clone();
    for j in 0..p.dim() {
        for s in p.col_ptr()[j]..p.col_ptr()[j + 1] {
            if p.row_idx()[s] < j {
                garbage[s] = f64::NAN;
            }
        }
    }
    let b = rhs(p.dim());
    let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
    ls.set_precision(FactorPrecision::Mixed);
    ls.factorize(&garbage).unwrap();
    let mut x = b.clone();
    ls.solve_in_place(&mut x).unwrap();
    assert!(omega(&p, &v, &x, &b) <= MIXED_BACKWARD_ERROR_TOL);
    let mut y = b.clone();
    ls.solve_preconditioned(&garbage, &mut y, 1e-12, 20)
        .unwrap();
    assert!(backward_error(&p, &v, &y, &b) <= 1e-12);
}

/// `[[1, 2], [2, 1]]` (indefinite) and the zero-pivot `[[0, 1], [1, 0]]` and singular
/// `[[1, 1], [1, 1]]`, under both precisions: LDL^T, then LU, then a typed error.
#[test]
fn indefinite_matrices_fall_back_as_in_double_precision() {
    let p = SparsePattern::from_entries(2, &[(0, 0), (1, 0), (0, 1), (1, 1)]).unwrap();
    for precision in [FactorPrecision::Double, FactorPrecision::Mixed] {
        let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
        ls.set_precision(precision);
        assert_eq!(
            ls.factorize(&[1.0, 2.0, 2.0, 1.0]).unwrap(),
            FactorizationKind::Ldlt
        );
        let mut x = [3.0, 3.0];
        ls.solve_in_place(&mut x).unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-15 && (x[1] - 1.0).abs() < 1e-15,
            "{x:?}"
        );
        assert_eq!(
            ls.factorize(&[0.0, 1.0, 1.0, 0.0]).unwrap(),
            FactorizationKind::Lu
        );
        let mut y = [2.0, 5.0];
        ls.solve_in_place(&mut y).unwrap();
        assert_eq!(y, [5.0, 2.0]);
        assert!(matches!(
            ls.factorize(&[1.0, 1.0, 1.0, 1.0]),
            Err(NewtonError::SingularJacobian { .. })
        ));
        assert!(ls.solve_in_place(&mut y).is_err());
        let s = ls.stats();
        assert_eq!((s.llt_failures, s.ldlt_failures), (1, 2), "{precision:?}");
        let fallbacks = if precision == FactorPrecision::Mixed {
            3
        } else {
            0
        };
        assert_eq!(s.f64_fallbacks, fallbacks, "{precision:?}");
    }
}

/// The matrix of the oscillator stability probe (`crates/stability/tests/regions.rs`) for
/// linearized backward Euler at `w dt = 1e4`, `zeta = 0.7`: `(1 + 2 zeta w dt + (w dt)^2) I_3`,
/// with the right-hand sides of its two probe steps. The probe reads `x_1 = 1 + dv ~ 1e-8`, so
/// a relative error `e` in `dv` is `1e8 e` in the amplification: the probe needs `dv` as
/// accurate as the `f64` solve gives it (a few `u`). The normwise stop at `1e-14` left
/// `8e-15` (and failed the probe); the componentwise stop iterates to `f64` round-off.
#[test]
fn mixed_is_as_accurate_as_f64_on_the_stability_probe_matrix() {
    let a = 1.0 + 1.4e4 + 1e8;
    let p = SparsePattern::from_entries(3, &[(0, 0), (1, 1), (2, 2)]).unwrap();
    let v = [a; 3];
    for b0 in [-1e8, -(a - 1.0)] {
        let b = [b0, 0.0, 0.0];
        let exact = b0 / a; // one correctly rounded division
        for precision in [FactorPrecision::Double, FactorPrecision::Mixed] {
            let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
            ls.set_precision(precision);
            ls.factorize(&v).unwrap();
            assert_eq!(ls.factor_is_f32(), precision == FactorPrecision::Mixed);
            let mut x = b;
            ls.solve_in_place(&mut x).unwrap();
            // f64 Cholesky: a rounded square root and two divisions, within 4u.
            let error = (x[0] - exact).abs() / exact.abs();
            assert!(
                error <= 2.0 * f64::EPSILON,
                "{precision:?} b0={b0}: relative error {error:e}"
            );
            assert_eq!(&x[1..], &[0.0, 0.0]);
            assert!(omega(&p, &v, &x, &b) <= MIXED_BACKWARD_ERROR_TARGET);
            assert_eq!(ls.stats().f64_fallbacks, 0);
        }
    }
}

/// A cloth matrix with rows of about 1 and about 1e8 (`D A D` with `D` = 1 or 1e4 on
/// alternating nodes, like a soft cloth pinned to stiff springs): the normwise stop measures
/// every row against `|A|_inf ~ 1e8`, so the rows of 1 could keep residuals of `1e-6`; the
/// componentwise stop gives every row the backward error of the `f64` solve.
#[test]
fn mixed_meets_the_f64_componentwise_backward_error_on_badly_scaled_rows() {
    for m in [8, 16] {
        let (p, mut v) = cloth_matrix(m, 0.0);
        let d: Vec<f64> = (0..p.dim())
            .map(|i| if (i / 3) % 2 == 0 { 1.0 } else { 1e4 })
            .collect();
        for j in 0..p.dim() {
            for k in p.col_ptr()[j]..p.col_ptr()[j + 1] {
                v[k] *= d[p.row_idx()[k]] * d[j];
            }
        }
        let b = rhs(p.dim());
        let mut errors = Vec::new();
        for precision in [FactorPrecision::Double, FactorPrecision::Mixed] {
            let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
            ls.set_precision(precision);
            ls.factorize(&v).unwrap();
            let mut x = b.clone();
            ls.solve_in_place(&mut x).unwrap();
            assert_eq!(ls.stats().f64_fallbacks, 0, "m={m} {precision:?}");
            errors.push(omega(&p, &v, &x, &b));
        }
        let (e64, e_mixed) = (errors[0], errors[1]);
        assert!(e64 <= MIXED_BACKWARD_ERROR_TOL, "m={m} f64: {e64:e}");
        assert!(e_mixed <= e64, "m={m}: mixed {e_mixed:e} above f64 {e64:e}");
        assert!(
            e_mixed <= MIXED_BACKWARD_ERROR_TOL,
            "m={m} mixed: {e_mixed:e}"
        );
    }
}
