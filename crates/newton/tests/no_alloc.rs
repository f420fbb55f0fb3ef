//! After one warm-up, `LinearSolver::factorize` + `solve_in_place` and `NewtonSolver::solve`
//! perform zero heap allocations (counted by a global allocator, per thread).
//!
//! Exception, faer's **supernodal LU** (`MatrixKind::General` and the LU fallback on patterns where
//! the analysis picks it, e.g. cloth-16 and larger): in faer 0.24.4,
//! `sparse::linalg::lu::supernodal::factorize_supernodal_numeric_lu` allocates on every call and
//! offers no way to pass that memory in:
//! * one `Vec` of per-supernode contribution slots (`contrib_work`, length = number of supernodes);
//! * for every supernode that has a Schur-complement (contribution) block, three buffers: the
//!   block values (`Vec<f64>`), its active-column counters (`Vec<usize>`) and its active-entry
//!   mask (`MatU8::with_dims`). Each is freed once its parent supernodes have consumed it.
//!
//! Everything else it uses (the L/U storage, the row/column compression lists, the permutation
//! arrays) is kept and reused across calls. So the count per factorization is
//! `1 + 3 * (supernodes with a contribution block)`: fixed by the supernodal structure (and the
//! pivot sequence), **constant** from call to call, never growing; `solve_in_place` stays at zero.
//! `check_supernodal_lu` asserts exactly that.

use timestep_newton::*;

include!("common/counting_alloc.rs");

/// 7-point stencil on an m^3 grid with diagonal `diag`; full symmetric pattern.
fn grid(m: usize, diag: f64) -> (SparsePattern, Vec<f64>) {
    let idx = |x: usize, y: usize, z: usize| x + m * (y + m * z);
    let n = m * m * m;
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
    let p = SparsePattern::from_entries(n, &e).unwrap();
    let mut v = vec![-1.0; p.nnz()];
    for i in 0..n {
        v[p.slot(i, i).unwrap()] = diag;
    }
    (p, v)
}

fn factor_solve(ls: &mut LinearSolver, v: &[f64], b: &mut [f64]) -> FactorizationKind {
    let kind = ls.factorize(v).unwrap();
    ls.solve_in_place(b).unwrap();
    kind
}

fn check_linear(m: usize, diag: f64, kind: MatrixKind, expect: FactorizationKind) {
    let (p, v) = grid(m, diag);
    let n = p.dim();
    let mut ls = LinearSolver::new(&p, kind).unwrap();
    if kind == MatrixKind::SymmetricPositiveDefinite {
        // 4^3 exercises the simplicial Cholesky, 12^3 the supernodal one.
        assert_eq!(ls.cholesky_is_supernodal(), Some(m >= 12), "{m}^3 grid");
    }
    let mut b = vec![1.0; n];
    assert_eq!(factor_solve(&mut ls, &v, &mut b), expect); // warm-up
    let mut v2 = v.clone();
    let (count, ()) = allocations(|| {
        for k in 0..5 {
            for (x, y) in v2.iter_mut().zip(&v) {
                *x = y * (1.0 + 0.01 * k as f64);
            }
            b.fill(1.0);
            assert_eq!(factor_solve(&mut ls, &v2, &mut b), expect);
        }
    });
    assert_eq!(
        count, 0,
        "m={m} diag={diag} {kind:?} -> {expect:?}: {count} allocations"
    );
}

/// The grid's graph Laplacian plus `delta I` (cond ~ 12 / delta).
fn grid_laplacian(m: usize, delta: f64) -> (SparsePattern, Vec<f64>) {
    let (p, mut v) = grid(m, 0.0);
    for j in 0..p.dim() {
        let degree = (p.col_ptr()[j + 1] - p.col_ptr()[j] - 1) as f64;
        v[p.slot(j, j).unwrap()] = degree + delta;
    }
    (p, v)
}

/// Mixed precision: `f32` factorization + refinement, the stalled-refinement `f64` fallback,
/// and `solve_preconditioned` (CG) allocate nothing after `set_precision` and a warm-up.
fn check_mixed(m: usize) {
    // Not the constant vector (the Laplacian's near-null direction).
    let fill_rhs = |b: &mut [f64]| {
        for (i, x) in b.iter_mut().enumerate() {
            *x = (i % 5) as f64 - 2.0;
        }
    };
    for (delta, fallback) in [(1e-2, false), (1e-9, true)] {
        let (p, v) = grid_laplacian(m, delta);
        let n = p.dim();
        let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
        ls.set_precision(FactorPrecision::Mixed);
        let mut b = vec![0.0; n];
        fill_rhs(&mut b);
        factor_solve(&mut ls, &v, &mut b); // warm-up
        let mut v2 = v.clone();
        let before = ls.stats().clone();
        let (count, ()) = allocations(|| {
            for k in 0..3 {
                for (x, y) in v2.iter_mut().zip(&v) {
                    *x = y * (1.0 + 0.01 * k as f64);
                }
                fill_rhs(&mut b);
                assert_eq!(factor_solve(&mut ls, &v2, &mut b), FactorizationKind::Llt);
                fill_rhs(&mut b);
                ls.solve_preconditioned(&v, &mut b, 1e-10, 100).unwrap();
            }
        });
        let s = ls.stats();
        assert_eq!(
            s.f64_fallbacks - before.f64_fallbacks,
            if fallback { 3 } else { 0 }
        );
        // (With cond ~ 1e10 the f32 LL^T itself may fail: the factorize-time fallback.)
        let f32_factors = s.mixed_factorizations - before.mixed_factorizations;
        assert!(
            f32_factors == 3 || fallback && f32_factors >= 1,
            "{f32_factors}"
        );
        assert!(s.linear_iterations > before.linear_iterations);
        assert_eq!(count, 0, "mixed m={m} delta={delta}: {count} allocations");
    }
}

/// Cloth-like matrix (see `tests/cloth.rs`).
#[allow(dead_code)]
mod cloth {
    use timestep_newton::SparsePattern;
    include!("common/cloth_matrix.rs");
    pub fn build(m: usize, asym: f64) -> (SparsePattern, Vec<f64>) {
        cloth_matrix(m, asym)
    }
}

/// Supernodal LU: per `factorize` a constant, nonzero number of allocations (see the module doc),
/// the same on every call after warm-up; `solve_in_place` allocates nothing. Returns the count.
fn check_supernodal_lu(p: &SparsePattern, v: &[f64]) -> usize {
    let n = p.dim();
    let mut ls = LinearSolver::new(p, MatrixKind::General).unwrap();
    assert_eq!(ls.lu_is_supernodal(), Some(true), "n = {n} goes supernodal");
    let mut b = vec![1.0; n];
    assert_eq!(factor_solve(&mut ls, v, &mut b), FactorizationKind::Lu); // warm-up
    let mut v2 = v.to_vec();
    let mut per_call = Vec::new();
    for k in 0..5 {
        for (x, y) in v2.iter_mut().zip(v) {
            *x = y * (1.0 + 0.01 * k as f64);
        }
        let (count, kind) = allocations(|| ls.factorize(&v2).unwrap());
        assert_eq!(kind, FactorizationKind::Lu);
        per_call.push(count);
        b.fill(1.0);
        let (count, ()) = allocations(|| ls.solve_in_place(&mut b).unwrap());
        assert_eq!(count, 0, "supernodal LU solve allocated {count} times");
    }
    assert!(
        per_call[0] > 0 && (per_call[0] - 1) % 3 == 0,
        "faer 0.24.4 supernodal LU: 1 + 3 k allocations per call, got {per_call:?}"
    );
    assert!(
        per_call.iter().all(|&c| c == per_call[0]),
        "n = {n}: allocations per supernodal LU factorization not constant: {per_call:?}"
    );
    per_call[0]
}

/// r_i = u_i^3 + s u_i + k (L u)_i - c_i on a grid with stencil L; SPD (s > 0) or General.
struct GridProblem {
    pattern: SparsePattern,
    lap: Vec<f64>,
    c: Vec<f64>,
    s: f64,
    kind: MatrixKind,
    tmp: Vec<f64>,
}

impl NonlinearProblem for GridProblem {
    fn dim(&self) -> usize {
        self.c.len()
    }
    fn jacobian_pattern(&self) -> &SparsePattern {
        &self.pattern
    }
    fn matrix_kind(&self) -> MatrixKind {
        self.kind
    }
    fn residual(&mut self, u: &[f64], r: &mut [f64]) {
        self.pattern.mul_vec(&self.lap, u, &mut self.tmp);
        for i in 0..u.len() {
            r[i] = u[i].powi(3) + self.s * u[i] + self.tmp[i] - self.c[i];
        }
    }
    fn jacobian(&mut self, u: &[f64], v: &mut [f64]) {
        v.copy_from_slice(&self.lap);
        for (i, ui) in u.iter().enumerate() {
            v[self.pattern.slot(i, i).unwrap()] += 3.0 * ui * ui + self.s;
        }
    }
}

fn check_newton(m: usize, kind: MatrixKind, s: f64) {
    let (pattern, lap) = grid(m, 6.0);
    let n = pattern.dim();
    let mut lap = lap;
    if kind == MatrixKind::General {
        // Make the Jacobian non-symmetric: scale the lower triangle.
        for j in 0..n {
            let range = pattern.col_ptr()[j]..pattern.col_ptr()[j + 1];
            for (v, &row) in lap[range.clone()].iter_mut().zip(&pattern.row_idx()[range]) {
                if row > j {
                    *v *= 0.5;
                }
            }
        }
    }
    let c: Vec<f64> = (0..n).map(|i| ((i % 7) as f64) - 3.0).collect();
    let mut prob = GridProblem {
        pattern,
        lap,
        c,
        s,
        kind,
        tmp: vec![0.0; n],
    };
    let mut solver = NewtonSolver::new(&prob, NewtonOptions::default()).unwrap();
    let mut u = vec![0.0; n];
    solver.solve(&mut prob, &mut u).unwrap(); // warm-up
    let mut obs = NoObserver;
    let (count, iters) = allocations(|| {
        let mut iters = 0;
        for k in 0..3 {
            u.fill(0.1 * k as f64 - 0.5);
            iters += solver.solve(&mut prob, &mut u).unwrap().iterations;
            u.fill(1.0);
            iters += solver
                .solve_observed(&mut prob, &mut u, &mut obs)
                .unwrap()
                .iterations;
        }
        iters
    });
    assert!(iters >= 6, "solves did real work: {iters} iterations");
    assert_eq!(
        count, 0,
        "NewtonSolver::solve m={m} {kind:?}: {count} allocations"
    );

    // A failing solve (iteration limit) does not allocate either.
    solver.options_mut().max_iters = 1;
    u.fill(5.0);
    let (count, res) = allocations(|| solver.solve(&mut prob, &mut u).map(|_| ()));
    assert!(matches!(res, Err(NewtonError::NotConverged { .. })));
    assert_eq!(count, 0, "failed solve allocated {count} times");
}

#[test]
fn no_allocations_after_warm_up() {
    // The counter works: one Vec is one allocation, a warm-up-free LinearSolver::new allocates.
    assert_eq!(allocations(|| std::hint::black_box(vec![1u8; 10])).0, 1);
    let (p, _) = grid(12, 7.0);
    let (count, ls) = allocations(|| LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite));
    assert!(count > 0);
    assert_eq!(
        ls.unwrap().cholesky_is_supernodal(),
        Some(true),
        "12^3 grid exercises supernodal"
    );

    // Simplicial Cholesky (small), supernodal Cholesky (12^3 = 1728 unknowns).
    check_linear(
        4,
        7.0,
        MatrixKind::SymmetricPositiveDefinite,
        FactorizationKind::Llt,
    );
    check_linear(
        12,
        7.0,
        MatrixKind::SymmetricPositiveDefinite,
        FactorizationKind::Llt,
    );
    // Indefinite: LLT fails, LDLT succeeds (simplicial and supernodal).
    check_linear(
        4,
        2.5,
        MatrixKind::SymmetricPositiveDefinite,
        FactorizationKind::Ldlt,
    );
    check_linear(
        12,
        2.5,
        MatrixKind::SymmetricPositiveDefinite,
        FactorizationKind::Ldlt,
    );
    // General LU: simplicial (small) is allocation-free.
    let (p, _) = grid(4, 7.0);
    let ls = LinearSolver::new(&p, MatrixKind::General).unwrap();
    assert_eq!(ls.lu_is_supernodal(), Some(false));
    check_linear(4, 7.0, MatrixKind::General, FactorizationKind::Lu);
    // Supernodal LU (12^3 grid, cloth-16, nonsymmetric cloth-16): constant count per call.
    let (p, v) = grid(12, 7.0);
    let c_grid = check_supernodal_lu(&p, &v);
    let (p, v) = cloth::build(16, 0.0);
    let c_cloth = check_supernodal_lu(&p, &v);
    let (p, v) = cloth::build(16, 0.5);
    let c_cloth_asym = check_supernodal_lu(&p, &v);
    eprintln!(
        "allocations per supernodal LU factorization: grid-12^3 {c_grid}, cloth-16 {c_cloth}, \
         nonsymmetric cloth-16 {c_cloth_asym}"
    );

    // Mixed precision, simplicial (4^3) and supernodal (12^3).
    check_mixed(4);
    check_mixed(12);

    check_newton(4, MatrixKind::SymmetricPositiveDefinite, 1.0);
    check_newton(10, MatrixKind::SymmetricPositiveDefinite, 1.0);
    check_newton(6, MatrixKind::General, 1.0);
}
