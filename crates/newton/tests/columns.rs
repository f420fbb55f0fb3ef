//! `LinearSolver::solve_columns_in_place`: every column gets the bits of `solve_in_place`, on
//! every factorization (`LL^T`, `LDL^T`, LU simplicial and supernodal, the lazy LU fallback of an
//! SPD solver, mixed precision with and without its `f64` fallback), and after
//! `reserve_columns(ncols)` and a first factorization it does not allocate.

use timestep_newton::*;

include!("common/counting_alloc.rs");

#[allow(dead_code)]
mod cloth {
    use timestep_newton::SparsePattern;
    include!("common/cloth_matrix.rs");
    pub fn build(m: usize, asym: f64) -> (SparsePattern, Vec<f64>) {
        cloth_matrix(m, asym)
    }
}

const NCOLS: usize = 3;

/// 7-point stencil on an m^3 grid: `diag` on the diagonal, `-1` off it, plus `shift` on the
/// diagonal; full symmetric pattern.
fn grid(m: usize, diag: f64) -> (SparsePattern, Vec<f64>) {
    let idx = |x: usize, y: usize, z: usize| x + m * (y + m * z);
    let mut e = Vec::new();
    for z in 0..m {
        for y in 0..m {
            for x in 0..m {
                let i = idx(x, y, z);
                e.push((i, i));
                for (ok, j) in [
                    (x > 0, i.wrapping_sub(1)),
                    (y > 0, i.wrapping_sub(m)),
                    (z > 0, i.wrapping_sub(m * m)),
                ] {
                    if ok {
                        e.push((i, j));
                        e.push((j, i));
                    }
                }
            }
        }
    }
    let p = SparsePattern::from_entries(m * m * m, &e).unwrap();
    let mut v = vec![-1.0; p.nnz()];
    for i in 0..p.dim() {
        v[p.slot(i, i).unwrap()] = diag;
    }
    (p, v)
}

/// The grid's graph Laplacian plus `delta I` (cond ~ 12 / delta): `delta = 1e-9` makes mixed
/// precision stall and fall back to `f64`.
fn grid_laplacian(m: usize, delta: f64) -> (SparsePattern, Vec<f64>) {
    let (p, mut v) = grid(m, 0.0);
    for j in 0..p.dim() {
        let degree = (p.col_ptr()[j + 1] - p.col_ptr()[j] - 1) as f64;
        v[p.slot(j, j).unwrap()] = degree + delta;
    }
    (p, v)
}

/// `[[0, 1], [1, 0]]` blocks coupled by one entry: `LL^T` and `LDL^T` fail, LU pivots.
fn saddle_point() -> (SparsePattern, Vec<f64>) {
    let n = 6;
    let mut e: Vec<_> = (0..n).map(|i| (i, i)).collect();
    for (i, j) in [(1, 0), (3, 2), (5, 4), (3, 0)] {
        e.extend([(i, j), (j, i)]);
    }
    let p = SparsePattern::from_entries(n, &e).unwrap();
    let mut v = vec![0.0; p.nnz()];
    for (i, j, a) in [(1, 0, 1.0), (3, 2, 1.0), (5, 4, 1.0), (3, 0, 0.25)] {
        v[p.slot(i, j).unwrap()] = a;
        v[p.slot(j, i).unwrap()] = a;
    }
    (p, v)
}

/// Three right-hand sides, column-major.
fn columns(n: usize) -> Vec<f64> {
    (0..n * NCOLS)
        .map(|k| ((k * 7 + k / n) % 11) as f64 - 5.0 + 0.125 * (k % 3) as f64)
        .collect()
}

fn solver(p: &SparsePattern, kind: MatrixKind, precision: FactorPrecision) -> LinearSolver {
    let mut ls = LinearSolver::new(p, kind).unwrap();
    ls.set_precision(precision);
    ls
}

/// Solves the columns one by one with `solve_in_place` and all at once with
/// `solve_columns_in_place` (on a second solver, same history) and compares bits and stats; then
/// counts the allocations of a second factorize + solve of the columns. Returns the
/// factorization kind.
fn check(
    p: &SparsePattern,
    v: &[f64],
    kind: MatrixKind,
    precision: FactorPrecision,
) -> FactorizationKind {
    let n = p.dim();
    let b = columns(n);

    let mut one = solver(p, kind, precision);
    let factor_kind = one.factorize(v).unwrap();
    let mut expected = b.clone();
    for column in expected.chunks_exact_mut(n) {
        one.solve_in_place(column).unwrap();
    }

    let mut many = solver(p, kind, precision);
    many.reserve_columns(NCOLS);
    assert_eq!(many.factorize(v).unwrap(), factor_kind);
    let mut x = b.clone();
    let (count, ()) = allocations(|| many.solve_columns_in_place(&mut x, NCOLS).unwrap());
    let what = format!("n = {n} {kind:?} {precision:?} -> {factor_kind:?}");
    assert_eq!(
        count, 0,
        "{what}: solve_columns_in_place allocated {count} times"
    );
    assert!(
        x.iter()
            .zip(&expected)
            .all(|(a, e)| a.to_bits() == e.to_bits()),
        "{what}: columns differ from solve_in_place"
    );
    assert_eq!(many.stats(), one.stats(), "{what}");

    // Again on a changed matrix: the same bits as the column-by-column solves, no allocation
    // (beyond faer's supernodal LU factorization, see tests/no_alloc.rs) in the solve.
    let v2: Vec<f64> = v.iter().map(|a| 1.01 * a).collect();
    assert_eq!(one.factorize(&v2).unwrap(), many.factorize(&v2).unwrap());
    let mut expected = b.clone();
    for column in expected.chunks_exact_mut(n) {
        one.solve_in_place(column).unwrap();
    }
    let mut x = b;
    let (count, ()) = allocations(|| many.solve_columns_in_place(&mut x, NCOLS).unwrap());
    assert_eq!(count, 0, "{what}: second solve allocated {count} times");
    assert!(
        x.iter()
            .zip(&expected)
            .all(|(a, e)| a.to_bits() == e.to_bits()),
        "{what}: second columns differ"
    );
    assert_eq!(many.stats(), one.stats(), "{what}");
    factor_kind
}

#[test]
fn columns_give_the_bits_of_single_solves_without_allocating() {
    use FactorPrecision::{Double, Mixed};
    use FactorizationKind::{Ldlt, Llt, Lu};
    use MatrixKind::{General, SymmetricPositiveDefinite as Spd};
    // Simplicial (4^3) and supernodal (12^3) Cholesky, LL^T and LDL^T.
    for m in [4, 12] {
        let (p, v) = grid(m, 7.0);
        assert_eq!(check(&p, &v, Spd, Double), Llt, "m = {m}");
        let (p, v) = grid(m, 2.5);
        assert_eq!(check(&p, &v, Spd, Double), Ldlt, "m = {m}");
        // LU, simplicial (4^3) and supernodal (12^3).
        let (p, v) = grid(m, 7.0);
        assert_eq!(check(&p, &v, General, Double), Lu, "m = {m}");
        // Mixed precision: refinement converges (1e-2) or stalls and falls back (1e-9).
        for delta in [1e-2, 1e-9] {
            let (p, v) = grid_laplacian(m, delta);
            check(&p, &v, Spd, Mixed);
        }
    }
    // The SPD solver's LU fallback, built after `reserve_columns`.
    let (p, v) = saddle_point();
    assert_eq!(check(&p, &v, Spd, Double), Lu);
    // Cloth-16, symmetric (supernodal LL^T) and not (supernodal LU).
    let (p, v) = cloth::build(16, 0.0);
    assert_eq!(check(&p, &v, Spd, Double), Llt);
    let (p, v) = cloth::build(16, 0.5);
    assert_eq!(check(&p, &v, General, Double), Lu);
}

#[test]
fn columns_errors() {
    let (p, v) = grid(3, 7.0);
    let n = p.dim();
    let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
    let mut x = vec![1.0; 2 * n];
    assert_eq!(
        ls.solve_columns_in_place(&mut x, 2),
        Err(NewtonError::NotFactorized)
    );
    ls.factorize(&v).unwrap();
    assert!(matches!(
        ls.solve_columns_in_place(&mut x, 3),
        Err(NewtonError::DimensionMismatch {
            expected,
            found,
            ..
        }) if expected == 3 * n && found == 2 * n
    ));
    // Without `reserve_columns` the first call grows the scratch memory and works.
    ls.solve_columns_in_place(&mut x, 2).unwrap();
    assert_eq!(ls.stats().solves, 2);
    // A singular matrix the factorization let through gives a non-finite column.
    let mut nan = vec![f64::NAN; 2 * n];
    assert!(matches!(
        ls.solve_columns_in_place(&mut nan, 2),
        Err(NewtonError::SingularJacobian { index: 0, .. })
    ));
}

#[test]
fn a_blocked_solve_solves_every_column_and_repeats_its_bits() {
    // Supernodal (12^3) LL^T: the blocked kernels' last bits differ from one-column solves.
    let (p, v) = grid(12, 6.5);
    let mut ls = solver(
        &p,
        MatrixKind::SymmetricPositiveDefinite,
        FactorPrecision::Double,
    );
    ls.factorize(&v).unwrap();
    assert_eq!(ls.cholesky_is_supernodal(), Some(true));
    let n = p.dim();
    let rhs = columns(n);
    let (mut blocked, mut again, mut single) = (rhs.clone(), rhs.clone(), rhs.clone());
    ls.reserve_columns(NCOLS);
    ls.solve_block_in_place(&mut blocked, NCOLS).unwrap();
    ls.solve_block_in_place(&mut again, NCOLS).unwrap();
    ls.solve_columns_in_place(&mut single, NCOLS).unwrap();
    assert_eq!(blocked, again, "the same input gives the same bits");
    let scale = single.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let worst = blocked
        .iter()
        .zip(&single)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(worst <= 1e-12 * scale, "{worst} against {scale}");
    // A x = b for each column: the residual of the blocked solution.
    for (c, x) in blocked.chunks_exact(n).enumerate() {
        let mut ax = vec![0.0; n];
        p.mul_vec(&v, x, &mut ax);
        let b = &rhs[c * n..(c + 1) * n];
        let r = ax
            .iter()
            .zip(b)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(r <= 1e-10, "column {c}: residual {r}");
    }
}
