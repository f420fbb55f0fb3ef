//! Modified Newton and lagged factorizations (`JacobianReuse`): same tolerances as full Newton,
//! fewer factorizations, refreshes counted when the matrix changes, the refresh rule's age, and
//! the LL^T -> LDL^T -> LU fallbacks and typed errors unchanged under every strategy.
use timestep_newton::*;

const STRATEGIES: [JacobianReuse; 3] = [
    JacobianReuse::Never,
    JacobianReuse::WithinSolve,
    JacobianReuse::AcrossSolves,
];

/// r_i(u) = u_i^3 - s u_i + k (2 u_i - u_{i-1} - u_{i+1}) - c_i on a path graph, J SPD for
/// `k >= 0` and `s < 0`; indefinite near 0 for `s > 0`.
struct Cubic {
    pattern: SparsePattern,
    s: f64,
    k: f64,
    c: Vec<f64>,
}

impl Cubic {
    fn new(n: usize, s: f64, k: f64, c: Vec<f64>) -> Self {
        let mut e = Vec::new();
        for i in 0..n {
            e.push((i, i));
            if i > 0 {
                e.extend([(i, i - 1), (i - 1, i)]);
            }
        }
        Self {
            pattern: SparsePattern::from_entries(n, &e).unwrap(),
            s,
            k,
            c,
        }
    }
}

impl NonlinearProblem for Cubic {
    fn dim(&self) -> usize {
        self.c.len()
    }
    fn jacobian_pattern(&self) -> &SparsePattern {
        &self.pattern
    }
    fn matrix_kind(&self) -> MatrixKind {
        MatrixKind::SymmetricPositiveDefinite
    }
    fn residual(&mut self, u: &[f64], r: &mut [f64]) {
        let n = u.len();
        for i in 0..n {
            let nb = if i > 0 { u[i - 1] } else { 0.0 } + if i + 1 < n { u[i + 1] } else { 0.0 };
            r[i] = u[i].powi(3) - self.s * u[i] + self.k * (2.0 * u[i] - nb) - self.c[i];
        }
    }
    fn jacobian(&mut self, u: &[f64], v: &mut [f64]) {
        let p = &self.pattern;
        for i in 0..u.len() {
            v[p.slot(i, i).unwrap()] += 3.0 * u[i] * u[i] - self.s + 2.0 * self.k;
            if i > 0 {
                v[p.slot(i, i - 1).unwrap()] -= self.k;
                v[p.slot(i - 1, i).unwrap()] -= self.k;
            }
        }
    }
}

fn options(reuse: JacobianReuse) -> NewtonOptions {
    NewtonOptions {
        abs_tol: 1e-12,
        rel_tol: 0.0,
        max_iters: 60,
        reuse,
        ..NewtonOptions::default()
    }
}

fn residual_norm(p: &mut Cubic, u: &[f64]) -> f64 {
    let mut r = vec![0.0; u.len()];
    p.residual(u, &mut r);
    r.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn forcing(n: usize, phase: f64) -> Vec<f64> {
    (0..n)
        .map(|i| 2.0 + (0.7 * i as f64 + phase).sin())
        .collect()
}

#[test]
fn modified_newton_meets_the_full_newton_tolerance_with_fewer_factorizations() {
    let n = 40;
    let mut solutions = Vec::new();
    let mut counts = Vec::new();
    for reuse in STRATEGIES {
        let mut p = Cubic::new(n, -1.0, 0.5, forcing(n, 0.0));
        let mut solver = NewtonSolver::new(&p, options(reuse)).unwrap();
        let mut u = vec![1.0; n];
        let report = solver.solve(&mut p, &mut u).unwrap().clone();
        assert_eq!(report.termination, Termination::Converged, "{reuse:?}");
        assert!(residual_norm(&mut p, &u) <= 1e-12, "{reuse:?}");
        assert_eq!(
            report.linear_iterations,
            report.iterations + report.rejected_reuses,
            "{reuse:?}: one solve per iteration and per rejected reuse"
        );
        counts.push((report.factorizations, report.iterations));
        solutions.push(u);
    }
    let (full, modified) = (counts[0], counts[1]);
    assert_eq!(full.0, full.1, "full Newton factorizes every iteration");
    assert!(
        modified.0 < full.0,
        "modified Newton factorized {} times, full Newton {}",
        modified.0,
        full.0
    );
    // J >= I here, so |u - u*| <= |r| <= 1e-12 for each: they agree to 2e-12.
    for u in &solutions[1..] {
        let diff = u
            .iter()
            .zip(&solutions[0])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(diff <= 2e-12, "{diff:e}");
    }
}

#[test]
fn a_lagged_factorization_serves_later_solves_until_its_age() {
    let n = 20;
    let mut p = Cubic::new(n, -1.0, 0.5, forcing(n, 0.0));
    let mut solver = NewtonSolver::new(&p, options(JacobianReuse::AcrossSolves)).unwrap();
    let mut u = vec![1.0; n];
    solver.solve(&mut p, &mut u).unwrap();
    let (mut fresh, mut refreshes) = (0, 0);
    // Slowly changing right-hand sides: the next solves start near their roots.
    for step in 1..=MAX_FACTORIZATION_AGE {
        p.c = forcing(n, 1e-3 * step as f64);
        let report = solver.solve(&mut p, &mut u).unwrap();
        assert!(residual_norm(&mut p, &u) <= 1e-12);
        fresh += report.factorizations;
        refreshes += report.refactorizations;
        if step < MAX_FACTORIZATION_AGE {
            assert_eq!(report.factorizations, 0, "solve {step} should reuse");
        }
    }
    assert_eq!((fresh, refreshes), (1, 1), "one refresh, at the age limit");
}

#[test]
fn a_sharp_change_of_the_matrix_is_refreshed_counted_and_still_converges() {
    let n = 20;
    let mut p = Cubic::new(n, -1.0, 0.5, forcing(n, 0.0));
    let mut solver = NewtonSolver::new(&p, options(JacobianReuse::AcrossSolves)).unwrap();
    let mut u = vec![1.0; n];
    solver.solve(&mut p, &mut u).unwrap();
    // Stiffen the coupling 200x: the held factor is now a poor approximation.
    p.k = 100.0;
    let report = solver.solve(&mut p, &mut u).unwrap();
    assert!(report.refactorizations >= 1, "{report:?}");
    assert!(residual_norm(&mut p, &u) <= 1e-12);
    // And the same with an explicit request.
    p.c = forcing(n, 0.5);
    solver.refresh_factorization();
    let report = solver.solve(&mut p, &mut u).unwrap();
    assert_eq!(report.refactorizations, 1);
    assert!(residual_norm(&mut p, &u) <= 1e-12);
}

#[test]
fn an_indefinite_matrix_falls_back_as_before_under_every_strategy() {
    for reuse in STRATEGIES {
        // J = 3u^2 - 1 + 2k near u = 0 with k = 0.1: indefinite, so LL^T fails, LDL^T works.
        let mut p = Cubic::new(6, 1.0, 0.1, vec![0.0; 6]);
        let mut s = NewtonSolver::new(&p, options(reuse)).unwrap();
        let mut u = vec![0.3, -0.2, 0.1, 0.25, -0.1, 0.05];
        let report = s.solve(&mut p, &mut u).unwrap();
        assert_eq!(
            report.factorization_kind,
            Some(FactorizationKind::Ldlt),
            "{reuse:?}"
        );
        assert!(report.non_llt_factorizations > 0);
        assert!(s.linear_solver().stats().llt_failures > 0);
        assert!(residual_norm(&mut p, &u) <= 1e-12, "{reuse:?}");
    }
}

/// Pairs `(a, b) = (u_2i, u_2i+1)` with `r_a = b + 0.1 a^3 - 1`, `r_b = a + 0.1 b^3 - 2`: the
/// gradient of `a b + (a^4 + b^4) / 40 - a - 2 b`, so `J = [[0.3 a^2, 1], [1, 0.3 b^2]]` is
/// symmetric, indefinite near the origin, and has a zero diagonal at `u = 0`.
struct ZeroDiagonal {
    pattern: SparsePattern,
}

impl ZeroDiagonal {
    fn new(pairs: usize) -> Self {
        let e: Vec<_> = (0..pairs)
            .flat_map(|i| {
                let (a, b) = (2 * i, 2 * i + 1);
                [(a, a), (a, b), (b, a), (b, b)]
            })
            .collect();
        Self {
            pattern: SparsePattern::from_entries(2 * pairs, &e).unwrap(),
        }
    }
}

impl NonlinearProblem for ZeroDiagonal {
    fn dim(&self) -> usize {
        self.pattern.dim()
    }
    fn jacobian_pattern(&self) -> &SparsePattern {
        &self.pattern
    }
    fn matrix_kind(&self) -> MatrixKind {
        MatrixKind::SymmetricPositiveDefinite
    }
    fn residual(&mut self, u: &[f64], r: &mut [f64]) {
        for i in 0..u.len() / 2 {
            let (a, b) = (u[2 * i], u[2 * i + 1]);
            r[2 * i] = b + 0.1 * a.powi(3) - 1.0;
            r[2 * i + 1] = a + 0.1 * b.powi(3) - 2.0;
        }
    }
    // Only the lower triangle, as the implicit steppers write a symmetric tangent: the LU
    // fallback must mirror it (the upper slot keeps the solver's zero).
    fn jacobian(&mut self, u: &[f64], v: &mut [f64]) {
        let p = &self.pattern;
        for i in 0..u.len() / 2 {
            let (a, b) = (2 * i, 2 * i + 1);
            v[p.slot(a, a).unwrap()] += 0.3 * u[a] * u[a];
            v[p.slot(b, b).unwrap()] += 0.3 * u[b] * u[b];
            v[p.slot(b, a).unwrap()] += 1.0;
        }
    }
}

#[test]
fn a_zero_pivot_falls_back_to_lu_under_every_strategy() {
    let mut solutions = Vec::new();
    for reuse in STRATEGIES {
        // At u = 0 the diagonal is zero: LL^T fails, LDL^T (no pivoting) meets a zero pivot,
        // LU with partial pivoting factors it; the solve still meets the tolerance.
        let mut p = ZeroDiagonal::new(3);
        let mut s = NewtonSolver::new(&p, options(reuse)).unwrap();
        let mut u = vec![0.0; 6];
        let report = s.solve(&mut p, &mut u).unwrap().clone();
        assert_eq!(report.termination, Termination::Converged, "{reuse:?}");
        let stats = s.linear_solver().stats();
        assert!(stats.llt_failures >= 1, "{reuse:?}: {stats:?}");
        assert!(stats.ldlt_failures >= 1, "{reuse:?}: {stats:?}");
        assert!(stats.lu_factorizations >= 1, "{reuse:?}: {stats:?}");
        assert!(report.non_llt_factorizations >= 1, "{reuse:?}");
        let mut r = vec![0.0; 6];
        p.residual(&u, &mut r);
        let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!(norm <= 1e-12, "{reuse:?}: |r| {norm:e}");
        solutions.push(u);
    }
    // Started at the same point, every strategy reaches the same root.
    for u in &solutions[1..] {
        let diff = u
            .iter()
            .zip(&solutions[0])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(diff <= 1e-10, "{diff:e}");
    }
}

/// r(u) = 1 with J = 0 on `Cubic`'s pattern: no root, a singular Jacobian everywhere.
struct Rootless<'a>(&'a SparsePattern);

impl NonlinearProblem for Rootless<'_> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn jacobian_pattern(&self) -> &SparsePattern {
        self.0
    }
    fn matrix_kind(&self) -> MatrixKind {
        MatrixKind::SymmetricPositiveDefinite
    }
    fn residual(&mut self, _u: &[f64], r: &mut [f64]) {
        r.fill(1.0);
    }
    fn jacobian(&mut self, _u: &[f64], _v: &mut [f64]) {}
}

#[test]
fn a_singular_matrix_is_a_typed_error_under_every_strategy_even_after_a_reuse() {
    for reuse in STRATEGIES {
        let n = 5;
        let mut p = Cubic::new(n, -1.0, 0.5, forcing(n, 0.0));
        let mut s = NewtonSolver::new(&p, options(reuse)).unwrap();
        let mut u = vec![1.0; n];
        s.solve(&mut p, &mut u).unwrap();
        // A lagged solver first tries its held factor: the residual does not decrease, the
        // reuse is rejected, and the fresh factorization of the zero matrix fails, typed.
        let before = u.clone();
        let err = s.solve(&mut Rootless(&p.pattern), &mut u).unwrap_err();
        assert!(
            matches!(err, NewtonError::SingularJacobian { iter: 1, .. }),
            "{reuse:?}: {err:?}"
        );
        let report = s.report();
        let rejected = usize::from(reuse == JacobianReuse::AcrossSolves);
        assert_eq!(report.rejected_reuses, rejected, "{reuse:?}");
        assert_eq!(u, before, "{reuse:?}: u keeps the last finite iterate");
        // The failed solve dropped the factor: the next solve factorizes afresh and converges.
        u.fill(1.0);
        let report = s.solve(&mut p, &mut u).unwrap();
        assert_eq!(report.refactorizations, 0, "{reuse:?}");
        assert!(report.factorizations >= 1);
    }
}
