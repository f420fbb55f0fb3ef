//! NewtonSolver: quadratic convergence, failures (singular, rootless, non-finite), line search, observer.

use timestep_newton::*;

fn tridiagonal_pattern(n: usize) -> SparsePattern {
    let mut e = Vec::new();
    for i in 0..n {
        e.push((i, i));
        if i > 0 {
            e.push((i, i - 1));
            e.push((i - 1, i));
        }
    }
    SparsePattern::from_entries(n, &e).unwrap()
}

/// r_i(u) = u_i^3 + u_i + k (2 u_i - u_{i-1} - u_{i+1}) + a (u_i - u_{i-1}) - c_i, with c chosen so
/// that `root` is the exact solution. `a = 0` gives a symmetric (SPD) Jacobian, `a != 0` a
/// non-symmetric one. Records every iterate at which the Jacobian is evaluated.
struct Chain {
    pattern: SparsePattern,
    k: f64,
    a: f64,
    c: Vec<f64>,
    kind: MatrixKind,
    iterates: Vec<Vec<f64>>,
}

impl Chain {
    fn new(root: &[f64], k: f64, a: f64, kind: MatrixKind) -> Self {
        let n = root.len();
        let mut this = Self {
            pattern: tridiagonal_pattern(n),
            k,
            a,
            c: vec![0.0; n],
            kind,
            iterates: Vec::new(),
        };
        let mut r = vec![0.0; n];
        this.residual(root, &mut r);
        this.c = r;
        this
    }
}

impl NonlinearProblem for Chain {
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
        let n = u.len();
        for i in 0..n {
            let left = if i > 0 { u[i - 1] } else { 0.0 };
            let right = if i + 1 < n { u[i + 1] } else { 0.0 };
            r[i] =
                u[i].powi(3) + u[i] + self.k * (2.0 * u[i] - left - right) + self.a * (u[i] - left)
                    - self.c[i];
        }
    }
    fn jacobian(&mut self, u: &[f64], v: &mut [f64]) {
        self.iterates.push(u.to_vec());
        let p = &self.pattern;
        for i in 0..u.len() {
            v[p.slot(i, i).unwrap()] += 3.0 * u[i] * u[i] + 1.0 + 2.0 * self.k + self.a;
            if i > 0 {
                v[p.slot(i, i - 1).unwrap()] += -self.k - self.a;
                v[p.slot(i - 1, i).unwrap()] += -self.k;
            }
        }
    }
}

fn err_norm(u: &[f64], root: &[f64]) -> f64 {
    u.iter()
        .zip(root)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn check_quadratic(kind: MatrixKind, a: f64, expect: FactorizationKind) {
    let n = 30;
    let root: Vec<f64> = (0..n).map(|i| 1.5 * (i as f64 * 0.4).sin()).collect();
    let mut prob = Chain::new(&root, 2.0, a, kind);
    let opts = NewtonOptions {
        abs_tol: 1e-13,
        ..NewtonOptions::default()
    };
    let mut solver = NewtonSolver::new(&prob, opts).unwrap();
    let mut u = vec![0.0; n];
    let report = solver.solve(&mut prob, &mut u).unwrap().clone();
    assert_eq!(report.termination, Termination::Converged);
    assert_eq!(report.factorization_kind, Some(expect));
    assert!(err_norm(&u, &root) < 1e-12);
    let mut errs: Vec<f64> = prob.iterates.iter().map(|x| err_norm(x, &root)).collect();
    errs.push(err_norm(&u, &root));
    // Ratios e_{k+1} / e_k^2 in the asymptotic regime (e_k small, e_{k+1} above round-off).
    let ratios: Vec<f64> = errs
        .windows(2)
        .filter(|w| w[0] < 0.1 && w[1] > 1e-14)
        .map(|w| w[1] / (w[0] * w[0]))
        .collect();
    assert!(!ratios.is_empty(), "errors {errs:?}");
    for r in &ratios {
        assert!(
            *r < 5.0,
            "not quadratic: ratios {ratios:?}, errors {errs:?}"
        );
    }
    // Quadratic convergence also shows in the residual: the last step gains many digits at once.
    let h = &report.residual_history;
    let m = h.len();
    assert!(h[m - 1] < 1e-3 * h[m - 2], "history {h:?}");
    assert!(report.iterations <= 10, "{report:?}");
}

#[test]
fn quadratic_convergence_spd() {
    check_quadratic(
        MatrixKind::SymmetricPositiveDefinite,
        0.0,
        FactorizationKind::Llt,
    );
}

#[test]
fn quadratic_convergence_general_lu() {
    check_quadratic(MatrixKind::General, 0.7, FactorizationKind::Lu);
}

/// A 1x1-blocks diagonal problem defined by closures.
struct Diag<R: FnMut(f64) -> f64, J: FnMut(f64) -> f64> {
    pattern: SparsePattern,
    n: usize,
    r: R,
    j: J,
    kind: MatrixKind,
}

fn diag<R: FnMut(f64) -> f64, J: FnMut(f64) -> f64>(n: usize, r: R, j: J) -> Diag<R, J> {
    let e: Vec<_> = (0..n).map(|i| (i, i)).collect();
    Diag {
        pattern: SparsePattern::from_entries(n, &e).unwrap(),
        n,
        r,
        j,
        kind: MatrixKind::General,
    }
}

impl<R: FnMut(f64) -> f64, J: FnMut(f64) -> f64> NonlinearProblem for Diag<R, J> {
    fn dim(&self) -> usize {
        self.n
    }
    fn jacobian_pattern(&self) -> &SparsePattern {
        &self.pattern
    }
    fn matrix_kind(&self) -> MatrixKind {
        self.kind
    }
    fn residual(&mut self, u: &[f64], r: &mut [f64]) {
        for i in 0..self.n {
            r[i] = (self.r)(u[i]);
        }
    }
    fn jacobian(&mut self, u: &[f64], v: &mut [f64]) {
        for i in 0..self.n {
            v[i] = (self.j)(u[i]);
        }
    }
}

#[test]
fn rootless_problem_fails_with_finite_residual() {
    let mut p = diag(3, |u| u * u + 1.0, |u| 2.0 * u);
    let mut solver = NewtonSolver::new(&p, NewtonOptions::default()).unwrap();
    let mut u = vec![0.3, -0.7, 1.9];
    let err = solver.solve(&mut p, &mut u).unwrap_err();
    let residual = match err {
        NewtonError::NotConverged { residual, .. } | NewtonError::Diverged { residual, .. } => {
            residual
        }
        other => panic!("unexpected {other:?}"),
    };
    // |r| >= sqrt(3) since each component is >= 1.
    assert!(
        residual.is_finite() && residual >= 3f64.sqrt() - 1e-12,
        "{residual}"
    );
    assert!(u.iter().all(|x| x.is_finite()), "{u:?}");
    let report = solver.report();
    assert_eq!(report.final_residual(), residual);
    assert!(matches!(
        report.termination,
        Termination::MaxIters | Termination::Diverged | Termination::StepTolerance
    ));
    assert!(report.residual_history.iter().all(|r| r.is_finite()));
}

#[test]
fn zero_jacobian_row_is_singular() {
    // r = (1 + u0^2 * 0, u1 - 2) with a Jacobian whose row 0 is identically zero.
    struct ZeroRow(SparsePattern);
    impl NonlinearProblem for ZeroRow {
        fn dim(&self) -> usize {
            2
        }
        fn jacobian_pattern(&self) -> &SparsePattern {
            &self.0
        }
        fn matrix_kind(&self) -> MatrixKind {
            MatrixKind::General
        }
        fn residual(&mut self, u: &[f64], r: &mut [f64]) {
            r[0] = 1.0;
            r[1] = u[1] - 2.0 + 0.5 * u[0];
        }
        fn jacobian(&mut self, _u: &[f64], v: &mut [f64]) {
            // (1,0) = 0.5, (1,1) = 1; row 0 stays zero.
            v[self.0.slot(1, 0).unwrap()] = 0.5;
            v[self.0.slot(1, 1).unwrap()] = 1.0;
        }
    }
    let p = SparsePattern::from_entries(2, &[(0, 0), (0, 1), (1, 0), (1, 1)]).unwrap();
    let mut prob = ZeroRow(p);
    let mut solver = NewtonSolver::new(&prob, NewtonOptions::default()).unwrap();
    let mut u = vec![0.25, 0.5];
    let err = solver.solve(&mut prob, &mut u).unwrap_err();
    assert!(
        matches!(err, NewtonError::SingularJacobian { iter: 1, .. }),
        "{err:?}"
    );
    assert_eq!(u, vec![0.25, 0.5], "u restored to the last finite iterate");
    assert_eq!(solver.report().termination, Termination::Failed);
    assert!(err.to_string().contains("iteration 1"));
}

#[test]
fn non_finite_jacobian_and_residual_errors() {
    // NaN Jacobian value.
    let mut p = diag(2, |u| u - 1.0, |_| f64::NAN);
    let mut s = NewtonSolver::new(&p, NewtonOptions::default()).unwrap();
    let mut u = vec![0.0, 0.0];
    assert_eq!(
        s.solve(&mut p, &mut u).unwrap_err(),
        NewtonError::NonFiniteJacobian { iter: 1 }
    );
    assert_eq!(u, vec![0.0, 0.0]);

    // NaN residual at the initial guess.
    let mut p = diag(2, |u| (u - 1.0).sqrt(), |_| 1.0);
    let mut s = NewtonSolver::new(&p, NewtonOptions::default()).unwrap();
    let mut u = vec![0.0, 0.0];
    assert_eq!(
        s.solve(&mut p, &mut u).unwrap_err(),
        NewtonError::NonFiniteResidual { iter: 0 }
    );

    // Residual finite only at the initial guess: every trial step fails -> NonFiniteResidual at iter 1.
    let mut p = diag(1, |u| if u == 0.5 { 1.0 } else { f64::NAN }, |_| 1.0);
    let mut s = NewtonSolver::new(&p, NewtonOptions::default()).unwrap();
    let mut u = vec![0.5];
    assert_eq!(
        s.solve(&mut p, &mut u).unwrap_err(),
        NewtonError::NonFiniteResidual { iter: 1 }
    );
    assert_eq!(u, vec![0.5]);
    assert_eq!(
        s.report().line_search_cuts,
        NewtonOptions::default().max_backtracks
    );
}

#[test]
fn non_finite_trial_points_are_cut_not_accepted() {
    // Root at u = 5, but the residual is NaN beyond u = 3: trials past 3 are cut, u stays finite.
    let mut p = diag(1, |u| if u > 3.0 { f64::NAN } else { u - 5.0 }, |_| 1.0);
    let mut s = NewtonSolver::new(&p, NewtonOptions::default()).unwrap();
    let mut u = vec![0.0];
    let err = s.solve(&mut p, &mut u).unwrap_err();
    assert!(
        matches!(
            err,
            NewtonError::NotConverged { .. } | NewtonError::NonFiniteResidual { .. }
        ),
        "{err:?}"
    );
    assert!(u[0].is_finite() && u[0] <= 3.0 && u[0] > 2.0, "{u:?}");
    assert!(s.report().line_search_cuts > 0);
}

#[test]
fn dimension_mismatches() {
    let mut p = diag(3, |u| u, |_| 1.0);
    let mut s = NewtonSolver::new(&p, NewtonOptions::default()).unwrap();
    let mut u = vec![0.0; 2];
    assert_eq!(
        s.solve(&mut p, &mut u).unwrap_err(),
        NewtonError::DimensionMismatch {
            what: "initial guess u",
            expected: 3,
            found: 2
        }
    );
    // Problem whose declared dimension disagrees with its pattern.
    let mut bad = diag(3, |u| u, |_| 1.0);
    bad.n = 4;
    assert!(matches!(
        NewtonSolver::new(&bad, NewtonOptions::default()).unwrap_err(),
        NewtonError::DimensionMismatch {
            expected: 4,
            found: 3,
            ..
        }
    ));
    // A solver built for 3 unknowns used on a 4-unknown problem.
    let mut other = diag(4, |u| u, |_| 1.0);
    let mut u4 = vec![1.0; 4];
    assert!(matches!(
        s.solve(&mut other, &mut u4).unwrap_err(),
        NewtonError::DimensionMismatch {
            what: "problem dimension",
            expected: 3,
            found: 4
        }
    ));
}

#[test]
fn line_search_globalizes_atan() {
    // Plain Newton on atan(u) diverges from |u0| > 1.39; the Armijo line search converges.
    let mut p = diag(1, f64::atan, |u| 1.0 / (1.0 + u * u));
    let opts = NewtonOptions {
        line_search: false,
        ..NewtonOptions::default()
    };
    let mut s = NewtonSolver::new(&p, opts).unwrap();
    let mut u = vec![3.0];
    assert!(s.solve(&mut p, &mut u).is_err());
    assert!(u[0].is_finite());

    s.options_mut().line_search = true;
    let mut u = vec![3.0];
    let report = s.solve(&mut p, &mut u).unwrap();
    assert_eq!(report.termination, Termination::Converged);
    assert!(report.line_search_cuts > 0);
    assert!(u[0].abs() < 1e-10);
}

#[test]
fn indefinite_jacobian_falls_back_and_converges() {
    // r = u^3 - u, J = 3u^2 - 1 < 0 near u = 0: SPD kind must fall back from LLT.
    let mut p = diag(4, |u| u * u * u - u, |u| 3.0 * u * u - 1.0);
    p.kind = MatrixKind::SymmetricPositiveDefinite;
    let mut s = NewtonSolver::new(&p, NewtonOptions::default()).unwrap();
    let mut u = vec![0.3, -0.2, 0.1, 0.25];
    let report = s.solve(&mut p, &mut u).unwrap();
    assert!(report.non_llt_factorizations > 0);
    assert_eq!(report.factorization_kind, Some(FactorizationKind::Ldlt));
    assert!(u.iter().all(|x| x.abs() < 1e-10), "{u:?}");
    assert!(s.linear_solver().stats().llt_failures > 0);
}

/// Gradient system of the potential E(u) = sum(u^4/4 + u^2/2 - c u): r = grad E, merit = E.
struct Potential {
    pattern: SparsePattern,
    c: Vec<f64>,
    merit_calls: usize,
}

impl NonlinearProblem for Potential {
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
        for i in 0..u.len() {
            r[i] = u[i].powi(3) + u[i] - self.c[i];
        }
    }
    fn jacobian(&mut self, u: &[f64], v: &mut [f64]) {
        for i in 0..u.len() {
            v[i] = 3.0 * u[i] * u[i] + 1.0;
        }
    }
    fn merit(&mut self, u: &[f64], _r: &[f64]) -> Option<f64> {
        self.merit_calls += 1;
        Some(
            u.iter()
                .zip(&self.c)
                .map(|(u, c)| u.powi(4) / 4.0 + u * u / 2.0 - c * u)
                .sum(),
        )
    }
}

#[test]
fn custom_merit_line_search_converges() {
    let n = 5;
    let e: Vec<_> = (0..n).map(|i| (i, i)).collect();
    let mut p = Potential {
        pattern: SparsePattern::from_entries(n, &e).unwrap(),
        c: vec![2.0, 10.0, 30.0, -68.0, 0.5],
        merit_calls: 0,
    };
    // |r0| ~ 1e6 here, so the default rel_tol would stop at |r| ~ 1e-4: use the absolute test only.
    let opts = NewtonOptions {
        rel_tol: 0.0,
        max_iters: 60,
        ..NewtonOptions::default()
    };
    let mut s = NewtonSolver::new(&p, opts).unwrap();
    let mut u = vec![100.0, -50.0, 0.0, 20.0, 1.0];
    let report = s.solve(&mut p, &mut u).unwrap();
    assert_eq!(report.termination, Termination::Converged);
    assert!(
        p.merit_calls > report.iterations,
        "custom merit used by the line search"
    );
    for (ui, ci) in u.iter().zip(&p.c) {
        assert!((ui.powi(3) + ui - ci).abs() < 1e-9);
    }
}

#[derive(Default)]
struct Recorder {
    iters: Vec<usize>,
    finals: usize,
}

impl NewtonObserver for Recorder {
    fn observe_iter(&mut self, state: &NewtonState) {
        assert!(state.residual.is_finite() && state.prev_residual.is_finite());
        self.iters.push(state.iter);
    }
    fn observe_final(&mut self, _report: &NewtonReport) {
        self.finals += 1;
    }
}

#[test]
fn observer_sees_every_iteration() {
    let root = [0.5, -1.0, 2.0, 0.0];
    let mut prob = Chain::new(&root, 1.0, 0.0, MatrixKind::SymmetricPositiveDefinite);
    let mut s = NewtonSolver::new(&prob, NewtonOptions::default()).unwrap();
    let mut rec = Recorder::default();
    let mut u = vec![0.0; 4];
    let report = s.solve_observed(&mut prob, &mut u, &mut rec).unwrap();
    let its = report.iterations;
    assert_eq!(rec.iters, (0..=its).collect::<Vec<_>>());
    assert_eq!(rec.finals, 1);
    assert_eq!(report.residual_history.len(), its + 1);
    assert_eq!(report.factorizations, its);

    // Already converged initial guess: zero iterations, one observation.
    let mut rec = Recorder::default();
    let mut u = root.to_vec();
    let report = s.solve_observed(&mut prob, &mut u, &mut rec).unwrap();
    assert_eq!(report.iterations, 0);
    assert_eq!(rec.iters, vec![0]);
}

#[test]
fn max_iters_reported() {
    let root = [0.5, -1.0, 2.0, 0.0];
    let mut prob = Chain::new(&root, 1.0, 0.0, MatrixKind::SymmetricPositiveDefinite);
    let opts = NewtonOptions {
        max_iters: 1,
        ..NewtonOptions::default()
    };
    let mut s = NewtonSolver::new(&prob, opts).unwrap();
    let mut u = vec![10.0; 4];
    let err = s.solve(&mut prob, &mut u).unwrap_err();
    assert!(
        matches!(err, NewtonError::NotConverged { iters: 1, .. }),
        "{err:?}"
    );
    assert_eq!(s.report().termination, Termination::MaxIters);
    assert!(u.iter().all(|x| x.is_finite()));
}

/// `r(u) = u - c` with a Jacobian reported `scale` times too large: every full step removes
/// exactly `1 / scale` of the residual, so the residual contracts by `1 - 1 / scale` per
/// iteration (a crawl for `scale = 20`: rate 0.95 > `STALL_RATE`).
struct Overdamped {
    pattern: SparsePattern,
    c: Vec<f64>,
    scale: f64,
}

impl NonlinearProblem for Overdamped {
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
        for i in 0..u.len() {
            r[i] = u[i] - self.c[i];
        }
    }
    fn jacobian(&mut self, _u: &[f64], values: &mut [f64]) {
        for i in 0..self.c.len() {
            values[self.pattern.slot(i, i).unwrap()] = self.scale;
        }
    }
}

#[test]
fn a_crawl_stops_after_stall_iters_slow_iterations_and_only_when_asked() {
    let diag: Vec<_> = (0..3).map(|i| (i, i)).collect();
    let problem = |scale| Overdamped {
        pattern: SparsePattern::from_entries(3, &diag).unwrap(),
        c: vec![1.0, -2.0, 0.5],
        scale,
    };
    // Rates 1 - 1/20 = 0.95 and 1 - 1/5 = 0.8 lie either side of STALL_RATE = 0.9.
    assert_eq!(STALL_RATE, 0.9);
    for (stall_iters, scale, expected) in [
        // rate 0.95 > STALL_RATE: stopped at the 5th slow iteration, not at max_iters.
        (5, 20.0, Termination::Stalled),
        (0, 20.0, Termination::MaxIters),
        // rate 0.8 <= STALL_RATE: never slow, runs to max_iters like before.
        (5, 5.0, Termination::MaxIters),
    ] {
        let mut prob = problem(scale);
        let opts = NewtonOptions {
            stall_iters,
            line_search: false,
            ..NewtonOptions::default()
        };
        let mut s = NewtonSolver::new(&prob, opts).unwrap();
        let mut u = vec![0.0; 3];
        let err = s.solve(&mut prob, &mut u).unwrap_err();
        let iters = if expected == Termination::Stalled {
            5
        } else {
            20
        };
        assert!(
            matches!(err, NewtonError::NotConverged { iters: i, .. } if i == iters),
            "stall_iters {stall_iters}, scale {scale}: {err:?}"
        );
        assert_eq!(s.report().termination, expected);
    }
    // A converging solve is untouched by the stall stop: same iterates, same report.
    let root = [0.5, -1.0, 2.0, 0.0];
    let run = |stall_iters| {
        let mut prob = Chain::new(&root, 1.0, 0.0, MatrixKind::SymmetricPositiveDefinite);
        let opts = NewtonOptions {
            stall_iters,
            ..NewtonOptions::default()
        };
        let mut s = NewtonSolver::new(&prob, opts).unwrap();
        let mut u = vec![10.0; 4];
        let report = s.solve(&mut prob, &mut u).unwrap().clone();
        (u, report)
    };
    assert_eq!(run(0), run(5));
}
