//! Cloth-like 3x3-block matrices (2D grid, neighbours up to 2 apart): LLT and (supernodal) LU
//! solve to a small residual at N = 16 and N = 32; the analysis picks supernodal factorizations.

use timestep_newton::{
    FactorPrecision, FactorizationKind, LinearSolver, MatrixKind, NewtonError, SparsePattern,
};

include!("common/cloth_matrix.rs");

/// Relative residual |A x - b| / |b| computed with `SparsePattern::mul_vec`.
fn rel_residual(p: &SparsePattern, v: &[f64], x: &[f64], b: &[f64]) -> f64 {
    let mut ax = vec![0.0; b.len()];
    p.mul_vec(v, x, &mut ax);
    let num: f64 = ax.iter().zip(b).map(|(a, b)| (a - b).powi(2)).sum();
    let den: f64 = b.iter().map(|b| b * b).sum();
    (num / den).sqrt()
}

fn rhs(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| ((i * 37) % 101) as f64 / 50.0 - 1.0)
        .collect()
}

fn check(m: usize, kind: MatrixKind) -> LinearSolver {
    let asym = if kind == MatrixKind::General {
        0.5
    } else {
        0.0
    };
    let (p, v) = cloth_matrix(m, asym);
    let n = p.dim();
    assert_eq!(n, 3 * m * m);
    assert!(p.is_structurally_symmetric());
    let mut ls = LinearSolver::new(&p, kind).unwrap();
    let expect = match kind {
        MatrixKind::SymmetricPositiveDefinite => FactorizationKind::Llt,
        MatrixKind::General => FactorizationKind::Lu,
    };
    let b = rhs(n);
    for k in 0..3 {
        // Same pattern, new values: scale the off-diagonal part.
        let s = 1.0 - 0.2 * k as f64;
        let vk: Vec<f64> = (0..n)
            .flat_map(|j| p.col_ptr()[j]..p.col_ptr()[j + 1])
            .map(|slot| {
                let diag = p.slot(col_of(&p, slot), col_of(&p, slot)) == Some(slot);
                if diag {
                    v[slot]
                } else {
                    s * v[slot]
                }
            })
            .collect();
        assert_eq!(ls.factorize(&vk).unwrap(), expect, "N = {m} {kind:?}");
        let mut x = b.clone();
        ls.solve_in_place(&mut x).unwrap();
        let r = rel_residual(&p, &vk, &x, &b);
        assert!(r < 1e-13, "N = {m} {kind:?} k = {k}: residual {r:.2e}");
        assert!(ls.factor_flops() > n as f64);
    }
    assert_eq!(ls.stats().symbolic_analyses, 1);
    assert_eq!(ls.stats().factorizations, 3);
    ls
}

fn col_of(p: &SparsePattern, slot: usize) -> usize {
    p.col_ptr().partition_point(|&c| c <= slot) - 1
}

#[test]
fn cloth_llt_n16_n32() {
    for m in [16, 32] {
        let ls = check(m, MatrixKind::SymmetricPositiveDefinite);
        // SUPERNODAL_THRESHOLD (0.25 of faer's default): cloths from N = 8 on are supernodal.
        assert_eq!(ls.cholesky_is_supernodal(), Some(true), "N = {m}");
        assert_eq!(ls.lu_is_supernodal(), None, "no LU fallback needed");
    }
}

#[test]
fn a_chain_stays_simplicial() {
    // A chain of 16 particles (3x3 blocks on the block tridiagonal, as chain-16's springs):
    // little fill, where faer's simplicial Cholesky measured 2x faster than supernodal.
    let n = 3 * 15;
    let mut entries = Vec::new();
    for bi in 0..15usize {
        for bj in bi.saturating_sub(1)..(bi + 2).min(15) {
            for a in 0..3 {
                for b in 0..3 {
                    entries.push((3 * bi + a, 3 * bj + b));
                }
            }
        }
    }
    let p = SparsePattern::from_entries(n, &entries).unwrap();
    let ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
    assert_eq!(ls.cholesky_is_supernodal(), Some(false));
}

#[test]
fn cloth_lu_n16_n32() {
    for m in [16, 32] {
        let ls = check(m, MatrixKind::General);
        assert_eq!(ls.lu_is_supernodal(), Some(true), "N = {m}");
        assert_eq!(ls.stats().lu_factorizations, 3);
    }
}

#[test]
fn cloth64_analysis_is_supernodal() {
    // cloth-64: 12288 unknowns; symbolic analyses only (the numeric runs are in the example).
    let (p, _) = cloth_matrix(64, 0.0);
    assert_eq!(p.dim(), 12288);
    let mut spd = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
    assert_eq!(spd.cholesky_is_supernodal(), Some(true));
    // Auto precision: mixed from MIXED_MIN_FLOPS on (cloth-64: 4.3e8 flops).
    spd.set_precision(FactorPrecision::Auto);
    assert_eq!(spd.precision(), FactorPrecision::Mixed);
    let general = LinearSolver::new(&p, MatrixKind::General).unwrap();
    assert_eq!(general.lu_is_supernodal(), Some(true));
}

#[test]
fn auto_precision_stays_double_below_mixed_min_flops() {
    // cloth-16 (3.8e6 flops) and cloth-32 (5.0e7): the refinement steps cost more than the
    // f32 factorization saves (docs/benchmarks.md).
    for m in [16, 32] {
        let (p, _) = cloth_matrix(m, 0.0);
        let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
        ls.set_precision(FactorPrecision::Auto);
        assert_eq!(ls.precision(), FactorPrecision::Double, "N = {m}");
    }
}

#[test]
fn supernodal_lu_detects_singular_matrices() {
    let (p, v) = cloth_matrix(16, 0.5);
    let n = p.dim();
    let mut ls = LinearSolver::new(&p, MatrixKind::General).unwrap();
    assert_eq!(ls.lu_is_supernodal(), Some(true));
    let row_slots = |r: usize| -> Vec<usize> { (0..n).filter_map(|j| p.slot(r, j)).collect() };
    for scale in [0.0, 1e-18] {
        // Row 100 zero (exactly singular) or tiny (pivot far below n*eps*max|A|).
        let mut w = v.clone();
        for s in row_slots(100) {
            w[s] *= scale;
        }
        assert!(
            matches!(ls.factorize(&w), Err(NewtonError::SingularJacobian { .. })),
            "scale {scale}"
        );
        assert_eq!(ls.last_factorization(), None);
    }
    // Two equal rows (rank deficient, no small entries): rows 201 and 202 belong to the same
    // node, so they have the same pattern.
    let mut w = v.clone();
    for j in 0..n {
        if let (Some(src), Some(dst)) = (p.slot(201, j), p.slot(202, j)) {
            w[dst] = v[src];
        }
    }
    let r = ls.factorize(&w);
    assert!(
        matches!(r, Err(NewtonError::SingularJacobian { .. })),
        "{r:?}"
    );
    // A regular matrix afterwards still factorizes.
    assert_eq!(ls.factorize(&v).unwrap(), FactorizationKind::Lu);
    assert_eq!(ls.stats().failed_factorizations, 3);
}
