//! Newton-Raphson with a backtracking Armijo line search on a fixed-pattern sparse Jacobian.

use crate::reuse::HeldFactorization;
use crate::shift::HessianShift;
use crate::{
    FactorPrecision, FactorizationKind, JacobianReuse, LinearSolver, MatrixKind, NewtonError,
    SparsePattern,
};

/// Relative size below which a change of a custom merit is rounding noise (1e-12).
const MERIT_RESOLUTION: f64 = 1e-12;

/// An iteration is slow when `|r_k| > STALL_RATE |r_{k-1}|` (it removes under 10% of the
/// residual); [`NewtonOptions::stall_iters`] consecutive slow iterations stop the solve.
pub const STALL_RATE: f64 = 0.9;

/// Longest memory of the nonmonotone line search ([`NewtonOptions::nonmonotone_memory`] is
/// clamped to `1..=NONMONOTONE_MAX_MEMORY`; the recent merits live in a fixed array).
pub const NONMONOTONE_MAX_MEMORY: usize = 16;

/// A nonlinear system `r(u) = 0` with a fixed-pattern sparse Jacobian `J = dr/du`.
pub trait NonlinearProblem {
    /// Number of unknowns (and of residual components).
    fn dim(&self) -> usize;
    /// The fixed sparsity pattern of `J`, declared once (full symmetric pattern for SPD kinds).
    fn jacobian_pattern(&self) -> &SparsePattern;
    /// Which factorization the Jacobian gets.
    fn matrix_kind(&self) -> MatrixKind;
    /// Writes `r(u)` into `r` (length `dim`).
    fn residual(&mut self, u: &[f64], r: &mut [f64]);
    /// Writes `J(u)` values in the pattern's slot order (`values` has length nnz; the solver zeroes it first).
    fn jacobian(&mut self, u: &[f64], values: &mut [f64]);
    /// Optional merit function for the line search (e.g. an incremental potential whose gradient is `r`); `None` => `0.5 |r|^2`.
    ///
    /// `r` is the residual already evaluated at `u`.
    fn merit(&mut self, _u: &[f64], _r: &[f64]) -> Option<f64> {
        None
    }
    /// Optional positive diagonal metric `D` of the Levenberg-Marquardt shift `J + mu D`
    /// ([`NewtonOptions::hessian_shift`]), e.g. the mass matrix; `false` (default) => `|diag J|`
    /// (Marquardt's scaling).
    fn shift_metric(&mut self, _d: &mut [f64]) -> bool {
        false
    }
}

/// Newton solver settings. Norms are Euclidean 2-norms over all unknowns, in the problem's units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Absolute residual tolerance: converged when `|r|_2 <= abs_tol`. Units of `r`; `>= 0`; default `1e-10`.
    pub abs_tol: f64,
    /// Relative residual tolerance: converged when `|r|_2 <= rel_tol * |r0|_2`. Dimensionless, `[0, 1)`; default `1e-10`.
    pub rel_tol: f64,
    /// Step tolerance: stop with `StepTolerance` when a full Newton step has `|du|_2 <= step_tol * (1 + |u|_2)`. Dimensionless; `>= 0`; default `1e-12`.
    pub step_tol: f64,
    /// Maximum Newton iterations (accepted updates of `u`); default `20`.
    pub max_iters: usize,
    /// Enable the backtracking Armijo line search; when `false` full steps are taken (only non-finite trials are cut). Default `true`.
    pub line_search: bool,
    /// Armijo sufficient-decrease constant `c1` in `(0, 1)`; larger demands more decrease. Default `1e-4`.
    pub armijo_c1: f64,
    /// Maximum step halvings per iteration; after that the smallest step is taken anyway. Default `10`.
    pub max_backtracks: usize,
    /// Divergence guard: stop with `Diverged` when `|r| > divergence_factor * |r0|`. Dimensionless, `> 1`; default `1e8`.
    pub divergence_factor: f64,
    /// Iterations always performed before the residual tests can stop the solve (0 or 1 in
    /// practice). 1 makes a linear problem solved exactly even when `|r0| <= abs_tol`,
    /// which matters when the unknowns are tiny compared with `abs_tol`. Default `0`.
    pub min_iters: usize,
    /// Whether a factorization is kept across iterations (modified Newton) or solves (lagged);
    /// default [`JacobianReuse::Never`] (full Newton). Refresh rule: `docs/newton.md`.
    pub reuse: JacobianReuse,
    /// Stop with [`Termination::Stalled`] (a `NotConverged` error) after this many consecutive
    /// iterations each slower than [`STALL_RATE`], so a caller that can cut the step does so
    /// early instead of at `max_iters`; 0 (default) never stops for that.
    pub stall_iters: usize,
    /// Levenberg-Marquardt shift for indefinite Hessians: when the problem has a custom merit
    /// (`r = grad merit`), factorize `J + mu D` with `mu` raised while the direction is not a
    /// descent direction or the line search cuts, lowered after full steps (rule and constants:
    /// `docs/newton.md`, "Levenberg-Marquardt shift"). Default `false` (plain Newton).
    pub hessian_shift: bool,
    /// Memory `M` of the nonmonotone line search on the default merit `0.5 |r|^2` (Grippo,
    /// Lampariello & Lucidi 1986): a trial is accepted when its merit is below the **largest**
    /// merit of the last `M` Newton iterates (the current one included, the initial guess not) plus the Armijo term, so the
    /// residual may rise for a while. `1` (default) is the monotone Armijo search; clamped to
    /// `1..=`[`NONMONOTONE_MAX_MEMORY`]; backward Euler and BDF2 use 4 (`docs/newton.md`).
    pub nonmonotone_memory: usize,
}

impl Default for NewtonOptions {
    /// `abs_tol 1e-10, rel_tol 1e-10, step_tol 1e-12, max_iters 20, line_search true, armijo_c1 1e-4, max_backtracks 10, divergence_factor 1e8, min_iters 0, reuse Never, stall_iters 0, hessian_shift false, nonmonotone_memory 1`.
    fn default() -> Self {
        Self {
            abs_tol: 1e-10,
            rel_tol: 1e-10,
            step_tol: 1e-12,
            max_iters: 20,
            line_search: true,
            armijo_c1: 1e-4,
            max_backtracks: 10,
            divergence_factor: 1e8,
            min_iters: 0,
            reuse: JacobianReuse::Never,
            stall_iters: 0,
            hessian_shift: false,
            nonmonotone_memory: 1,
        }
    }
}

/// Why the Newton iteration stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Termination {
    /// The residual met `abs_tol` or `rel_tol`.
    Converged,
    /// A full Newton step was below `step_tol`; success only if the residual is also small (see `solve`).
    StepTolerance,
    /// `max_iters` iterations were performed without convergence.
    MaxIters,
    /// [`NewtonOptions::stall_iters`] consecutive iterations each removed less than
    /// `1 - STALL_RATE` of the residual.
    Stalled,
    /// The residual exceeded `divergence_factor * |r0|`.
    Diverged,
    /// Stopped by an error (singular or non-finite Jacobian, non-finite residual, dimension mismatch).
    Failed,
}

/// Iteration state passed to a [`NewtonObserver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonState {
    /// Iteration number (0 = initial guess).
    pub iter: usize,
    /// Residual 2-norm after this iteration.
    pub residual: f64,
    /// Residual 2-norm before this iteration (equals `residual` at iteration 0).
    pub prev_residual: f64,
    /// Accepted line-search step length `t` in `(0, 1]` (1 at iteration 0).
    pub step_length: f64,
    /// Line-search halvings in this iteration.
    pub cuts: usize,
}

/// Per-solve report; its `Vec` is reused across solves (cleared, capacity kept) so `solve` does not allocate after warm-up.
#[derive(Debug, Clone, PartialEq)]
pub struct NewtonReport {
    /// Newton iterations performed (accepted updates of `u`).
    pub iterations: usize,
    /// Residual 2-norm at the initial guess and after each accepted iteration.
    pub residual_history: Vec<f64>,
    /// Successful Jacobian factorizations in this solve (= Jacobian evaluations).
    pub factorizations: usize,
    /// Factorizations that replaced one held for reuse because the refresh rule asked (poor
    /// contraction, a diverging or damped iteration, age, or [`NewtonSolver::refresh_factorization`]).
    pub refactorizations: usize,
    /// Linear solves with the held factorization (one per iteration, plus one per rejected
    /// reuse), plus the refinement corrections of mixed-precision solves.
    pub linear_iterations: usize,
    /// Iterations with a reused factorization whose residual did not decrease: discarded and
    /// redone with a fresh factorization.
    pub rejected_reuses: usize,
    /// Residual evaluations in this solve (initial, line-search trials and rejected reuses).
    pub residual_evals: usize,
    /// Total line-search halvings in this solve.
    pub line_search_cuts: usize,
    /// Iterations where no step length met the Armijo condition and the smallest step was taken anyway.
    pub line_search_failures: usize,
    /// Why the iteration stopped.
    pub termination: Termination,
    /// Factorization used at the last iteration (`None` if none succeeded).
    pub factorization_kind: Option<FactorizationKind>,
    /// Iterations in this solve whose factorization was not `LL^T` (an SPD fallback or a General LU).
    pub non_llt_factorizations: usize,
    /// Factorizations redone with a larger Levenberg-Marquardt shift because the shifted
    /// direction was not a descent direction of the merit (included in `factorizations`).
    pub shift_raises: usize,
}

impl NewtonReport {
    fn new(capacity: usize) -> Self {
        Self {
            iterations: 0,
            residual_history: Vec::with_capacity(capacity),
            factorizations: 0,
            refactorizations: 0,
            linear_iterations: 0,
            rejected_reuses: 0,
            residual_evals: 0,
            line_search_cuts: 0,
            line_search_failures: 0,
            termination: Termination::Failed,
            factorization_kind: None,
            non_llt_factorizations: 0,
            shift_raises: 0,
        }
    }

    fn reset(&mut self) {
        self.iterations = 0;
        self.residual_history.clear();
        self.factorizations = 0;
        self.refactorizations = 0;
        self.linear_iterations = 0;
        self.rejected_reuses = 0;
        self.residual_evals = 0;
        self.line_search_cuts = 0;
        self.line_search_failures = 0;
        self.termination = Termination::Failed;
        self.factorization_kind = None;
        self.non_llt_factorizations = 0;
        self.shift_raises = 0;
    }

    /// Residual 2-norm at the initial guess (NaN before any solve).
    pub fn initial_residual(&self) -> f64 {
        self.residual_history.first().copied().unwrap_or(f64::NAN)
    }

    /// Residual 2-norm at the final iterate (NaN before any solve).
    pub fn final_residual(&self) -> f64 {
        self.residual_history.last().copied().unwrap_or(f64::NAN)
    }
}

/// Observer called at the initial guess, after each iteration and at the end (e.g. for `--verbose`).
pub trait NewtonObserver {
    /// Called with iteration 0 (initial guess) and after every accepted iteration.
    fn observe_iter(&mut self, state: &NewtonState);
    /// Called once when the solve ends, successfully or not.
    fn observe_final(&mut self, _report: &NewtonReport) {}
}

/// Observer that does nothing (used by [`NewtonSolver::solve`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl NewtonObserver for NoObserver {
    fn observe_iter(&mut self, _state: &NewtonState) {}
}

/// Preallocated vectors of a [`NewtonSolver`].
#[derive(Debug, Clone)]
struct NewtonWorkspace {
    r: Vec<f64>,
    r_trial: Vec<f64>,
    du: Vec<f64>,
    u_trial: Vec<f64>,
    jac_values: Vec<f64>,
    /// Slot of each diagonal entry (`usize::MAX` where the pattern has none).
    diag_slots: Vec<usize>,
    /// The unshifted diagonal of `J` at the current factorization.
    jac_diag: Vec<f64>,
    /// The shift metric `D`.
    metric: Vec<f64>,
    /// True when `metric` holds the problem's own metric for this solve.
    problem_metric: bool,
}

/// Newton-Raphson solver owning its options, workspace, linear solver and last report.
///
/// ```
/// use timestep_newton::*;
/// /// r_i(u) = u_i^3 + u_i - c_i (diagonal Jacobian 3 u_i^2 + 1)
/// struct Cubic { pattern: SparsePattern, c: Vec<f64> }
/// impl NonlinearProblem for Cubic {
///     fn dim(&self) -> usize { self.c.len() }
///     fn jacobian_pattern(&self) -> &SparsePattern { &self.pattern }
///     fn matrix_kind(&self) -> MatrixKind { MatrixKind::SymmetricPositiveDefinite }
///     fn residual(&mut self, u: &[f64], r: &mut [f64]) {
///         for i in 0..u.len() { r[i] = u[i].powi(3) + u[i] - self.c[i]; }
///     }
///     fn jacobian(&mut self, u: &[f64], v: &mut [f64]) {
///         for i in 0..u.len() { v[self.pattern.slot(i, i).unwrap()] = 3.0 * u[i] * u[i] + 1.0; }
///     }
/// }
/// let n = 3;
/// let diag: Vec<_> = (0..n).map(|i| (i, i)).collect();
/// let mut p = Cubic { pattern: SparsePattern::from_entries(n, &diag)?, c: vec![2.0, 10.0, 30.0] };
/// let mut solver = NewtonSolver::new(&p, NewtonOptions::default())?;
/// let mut u = vec![0.0; n];
/// let report = solver.solve(&mut p, &mut u)?;
/// assert_eq!(report.termination, Termination::Converged);
/// assert!((u[0] - 1.0).abs() < 1e-10 && (u[1] - 2.0).abs() < 1e-10 && (u[2] - 3.0).abs() < 1e-10);
/// # Ok::<(), NewtonError>(())
/// ```
#[derive(Debug)]
pub struct NewtonSolver {
    options: NewtonOptions,
    ws: NewtonWorkspace,
    linear: LinearSolver,
    held: HeldFactorization,
    shift: HessianShift,
    report: NewtonReport,
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// `out = -v`.
fn negate_into(out: &mut [f64], v: &[f64]) {
    for (o, x) in out.iter_mut().zip(v) {
        *o = -x;
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Keeps the unshifted diagonal of the freshly evaluated `J`, and `|diag J|` (1 where it is 0)
/// as the metric when the problem gives none; returns `max(0, max_i(-J_ii / D_i))`.
fn save_diagonal(ws: &mut NewtonWorkspace) -> f64 {
    let mut negative = 0.0f64;
    for (i, &s) in ws.diag_slots.iter().enumerate() {
        let d = if s == usize::MAX {
            0.0
        } else {
            ws.jac_values[s]
        };
        ws.jac_diag[i] = d;
        if !ws.problem_metric {
            ws.metric[i] = if d == 0.0 { 1.0 } else { d.abs() };
        }
        negative = negative.max(-d / ws.metric[i]);
    }
    negative
}

/// Writes `diag(J) + mu D` into the diagonal slots of the value buffer.
fn apply_shift(ws: &mut NewtonWorkspace, mu: f64) {
    for (i, &s) in ws.diag_slots.iter().enumerate() {
        if s != usize::MAX {
            ws.jac_values[s] = ws.jac_diag[i] + mu * ws.metric[i];
        }
    }
}

impl NewtonSolver {
    /// Builds the solver for `problem`'s dimension and Jacobian pattern (runs the symbolic analysis).
    pub fn new<P: NonlinearProblem + ?Sized>(
        problem: &P,
        options: NewtonOptions,
    ) -> Result<Self, NewtonError> {
        let n = problem.dim();
        let pattern = problem.jacobian_pattern();
        if pattern.dim() != n {
            return Err(NewtonError::DimensionMismatch {
                what: "Jacobian pattern dimension",
                expected: n,
                found: pattern.dim(),
            });
        }
        let linear = LinearSolver::new(pattern, problem.matrix_kind())?;
        let report = NewtonReport::new(options.max_iters + 1);
        Ok(Self {
            options,
            ws: NewtonWorkspace {
                r: vec![0.0; n],
                r_trial: vec![0.0; n],
                du: vec![0.0; n],
                u_trial: vec![0.0; n],
                jac_values: vec![0.0; pattern.nnz()],
                diag_slots: (0..n)
                    .map(|i| pattern.slot(i, i).unwrap_or(usize::MAX))
                    .collect(),
                jac_diag: vec![0.0; n],
                metric: vec![0.0; n],
                problem_metric: false,
            },
            linear,
            held: HeldFactorization::default(),
            shift: HessianShift::default(),
            report,
        })
    }

    /// Solves in place from the initial guess `u`. `Ok(&report)` only if converged; else `Err`.
    ///
    /// Success means `Converged`, or `StepTolerance` with a small residual:
    /// `|r| <= max(sqrt(abs_tol), sqrt(rel_tol) * |r0|)`. On every error `u` holds the last
    /// finite iterate (never NaN) and [`report`](Self::report) describes the attempt.
    pub fn solve<P: NonlinearProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        u: &mut [f64],
    ) -> Result<&NewtonReport, NewtonError> {
        self.solve_observed(problem, u, &mut NoObserver)
    }

    /// Like [`solve`](Self::solve), calling `observer` at the initial guess, each iteration and the end.
    pub fn solve_observed<P: NonlinearProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        u: &mut [f64],
        observer: &mut dyn NewtonObserver,
    ) -> Result<&NewtonReport, NewtonError> {
        self.report.reset();
        let refinements = self.linear.stats().linear_iterations;
        // `run` sets Converged/StepTolerance/MaxIters/Diverged itself; any other exit stays `Failed`.
        let result = self.run(problem, u, observer);
        // Mixed precision: each solve may add refinement corrections.
        self.report.linear_iterations += self.linear.stats().linear_iterations - refinements;
        if result.is_err() {
            // A failed solve leaves nothing worth reusing (CVODE re-evaluates after a failure).
            self.held.discard();
        }
        observer.observe_final(&self.report);
        result.map(|()| &self.report)
    }

    fn check_dims<P: NonlinearProblem + ?Sized>(
        &self,
        problem: &P,
        u: &[f64],
    ) -> Result<(), NewtonError> {
        let n = self.ws.r.len();
        let checks = [
            ("problem dimension", problem.dim()),
            ("initial guess u", u.len()),
            (
                "Jacobian pattern dimension",
                problem.jacobian_pattern().dim(),
            ),
        ];
        for (what, found) in checks {
            if found != n {
                return Err(NewtonError::DimensionMismatch {
                    what,
                    expected: n,
                    found,
                });
            }
        }
        let nnz = problem.jacobian_pattern().nnz();
        if nnz != self.ws.jac_values.len() {
            return Err(NewtonError::DimensionMismatch {
                what: "Jacobian pattern nnz",
                expected: self.ws.jac_values.len(),
                found: nnz,
            });
        }
        Ok(())
    }

    fn run<P: NonlinearProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        u: &mut [f64],
        observer: &mut dyn NewtonObserver,
    ) -> Result<(), NewtonError> {
        self.check_dims(problem, u)?;
        let opts = self.options;
        let reuse = opts.reuse;
        self.held.begin_solve(reuse);
        let ws = &mut self.ws;
        let report = &mut self.report;

        problem.residual(u, &mut ws.r);
        report.residual_evals += 1;
        let r0 = norm(&ws.r);
        if !r0.is_finite() {
            return Err(NewtonError::NonFiniteResidual { iter: 0 });
        }
        report.residual_history.push(r0);
        observer.observe_iter(&NewtonState {
            iter: 0,
            residual: r0,
            prev_residual: r0,
            step_length: 1.0,
            cuts: 0,
        });
        if r0 <= opts.abs_tol && opts.min_iters == 0 || r0 == 0.0 {
            report.termination = Termination::Converged;
            return Ok(());
        }
        let mut res = r0;
        if opts.hessian_shift {
            ws.problem_metric = problem.shift_metric(&mut ws.metric)
                && ws.metric.iter().all(|&d| d > 0.0 && d.is_finite());
        }
        // Merit at the current iterate: the problem's if it provides one, else 0.5 |r|^2.
        let mut custom_merit = problem.merit(u, &ws.r).filter(|m| m.is_finite());

        let mut slow_iters = 0usize;
        // Default merits 0.5 |r|^2 of the latest Newton iterates, newest first (nonmonotone
        // search). The initial guess is not one of them: a rise up to its residual (the
        // predictor's error) would let the first, poorest linearizations wander.
        let memory = opts.nonmonotone_memory.clamp(1, NONMONOTONE_MAX_MEMORY);
        let mut recent = [0.0f64; NONMONOTONE_MAX_MEMORY];
        let mut recent_len = 0usize;
        for k in 1..=opts.max_iters {
            report.iterations = k;
            // A reused factorization gives an inexact Newton direction: its full step is taken
            // only if the residual decreases; otherwise the trial is discarded and this
            // iteration is redone with a fresh factorization (docs/newton.md, refresh rule).
            let mut reused = false;
            if !self.held.needs_factorization(reuse) {
                negate_into(&mut ws.du, &ws.r);
                self.linear
                    .solve_in_place(&mut ws.du)
                    .map_err(|e| e.at_iter(k))?;
                report.linear_iterations += 1;
                for ((ut, &ui), &di) in ws.u_trial.iter_mut().zip(u.iter()).zip(&ws.du) {
                    *ut = ui + di;
                }
                problem.residual(&ws.u_trial, &mut ws.r_trial);
                report.residual_evals += 1;
                let rt = norm(&ws.r_trial);
                if rt.is_finite() && rt < res {
                    reused = true;
                } else {
                    report.rejected_reuses += 1;
                    self.held.refresh();
                }
            }

            let (mut t, mut cuts, mut use_custom, mut trial_merit) =
                (1.0f64, 0usize, false, f64::NAN);
            // The Levenberg-Marquardt shift applies to iterations minimizing a custom merit.
            let shifting = opts.hessian_shift && custom_merit.is_some();
            if !reused {
                ws.jac_values.fill(0.0);
                problem.jacobian(u, &mut ws.jac_values);
                let negative = if shifting { save_diagonal(ws) } else { 0.0 };
                let mut refresh = self.held.is_refresh(reuse);
                loop {
                    if shifting {
                        apply_shift(ws, self.shift.mu);
                    }
                    self.held.discard();
                    let kind = self
                        .linear
                        .factorize(&ws.jac_values)
                        .map_err(|e| e.at_iter(k))?;
                    self.held.factorized();
                    report.factorizations += 1;
                    report.refactorizations += usize::from(refresh);
                    refresh = false;
                    report.factorization_kind = Some(kind);
                    if kind != FactorizationKind::Llt {
                        report.non_llt_factorizations += 1;
                    }
                    negate_into(&mut ws.du, &ws.r);
                    self.linear
                        .solve_in_place(&mut ws.du)
                        .map_err(|e| e.at_iter(k))?;
                    report.linear_iterations += 1;
                    // Not a descent direction of the merit (r . du >= 0): the shifted matrix is
                    // still indefinite along du; raise mu and factorize again (N-W Alg. 3.3).
                    if !shifting || dot(&ws.r, &ws.du) < 0.0 || !self.shift.raise(negative) {
                        break;
                    }
                    report.shift_raises += 1;
                }

                // Armijo slope phi'(0) along du. For 0.5|r|^2 with J du = -r it is -|r|^2. For a custom
                // merit phi with grad phi = r (an incremental potential) it is r.du; if that is not a
                // descent direction (indefinite J), this iteration uses 0.5|r|^2 instead.
                let r_sq = res * res;
                let (custom, m0, slope) = match custom_merit {
                    Some(m) => {
                        let s = dot(&ws.r, &ws.du);
                        if s < 0.0 {
                            (true, m, s)
                        } else {
                            (false, 0.5 * r_sq, -r_sq)
                        }
                    }
                    None => (false, 0.5 * r_sq, -r_sq),
                };
                use_custom = custom;
                // Armijo reference: phi(u) for a custom merit; for 0.5 |r|^2 the largest of the
                // last `memory` merits (GLL 1986; memory 1 gives phi(u) itself).
                let reference = if use_custom {
                    m0
                } else {
                    recent[..recent_len.min(memory)]
                        .iter()
                        .fold(m0, |a, &b| a.max(b))
                };

                loop {
                    for ((ut, &ui), &di) in ws.u_trial.iter_mut().zip(u.iter()).zip(&ws.du) {
                        *ut = ui + t * di;
                    }
                    problem.residual(&ws.u_trial, &mut ws.r_trial);
                    report.residual_evals += 1;
                    let rt = norm(&ws.r_trial);
                    let finite = rt.is_finite();
                    if finite {
                        trial_merit = if use_custom {
                            problem.merit(&ws.u_trial, &ws.r_trial).unwrap_or(f64::NAN)
                        } else {
                            0.5 * rt * rt
                        };
                        // Near a root a custom merit's decrease sinks below its rounding
                        // (|dphi| ~ |r|^2 against phi ~ 1): there a smaller residual decides.
                        let unresolved = use_custom
                            && trial_merit.is_finite()
                            && (trial_merit - m0).abs() <= MERIT_RESOLUTION * m0.abs()
                            && rt < res;
                        if !opts.line_search
                            || unresolved
                            || (trial_merit.is_finite()
                                && trial_merit <= reference + opts.armijo_c1 * t * slope)
                        {
                            break;
                        }
                    }
                    if cuts >= opts.max_backtracks {
                        if finite {
                            // No acceptable step: take the smallest one anyway and count it.
                            report.line_search_failures += 1;
                            break;
                        }
                        return Err(NewtonError::NonFiniteResidual { iter: k });
                    }
                    t *= 0.5;
                    cuts += 1;
                    report.line_search_cuts += 1;
                }
                if shifting {
                    // A cut step: the model H + mu D was trusted too far; a full one: less shift.
                    if cuts > 0 {
                        self.shift.raise(negative);
                    } else {
                        self.shift.lower();
                    }
                }
            }

            u.copy_from_slice(&ws.u_trial);
            core::mem::swap(&mut ws.r, &mut ws.r_trial);
            let prev = res;
            res = norm(&ws.r);
            self.held.after_iteration(res / prev, cuts);
            // A crawl: each iteration removes less than 1 - STALL_RATE of the residual.
            slow_iters = if res > STALL_RATE * prev {
                slow_iters + 1
            } else {
                0
            };
            custom_merit = if use_custom {
                Some(trial_merit).filter(|m| m.is_finite())
            } else {
                problem.merit(u, &ws.r).filter(|m| m.is_finite())
            };
            recent.copy_within(0..NONMONOTONE_MAX_MEMORY - 1, 1);
            recent[0] = 0.5 * res * res;
            recent_len = (recent_len + 1).min(NONMONOTONE_MAX_MEMORY);
            report.residual_history.push(res);
            observer.observe_iter(&NewtonState {
                iter: k,
                residual: res,
                prev_residual: prev,
                step_length: t,
                cuts,
            });

            if k >= opts.min_iters && (res <= opts.abs_tol || res <= opts.rel_tol * r0) {
                report.termination = Termination::Converged;
                return Ok(());
            }
            if res > opts.divergence_factor * r0 {
                report.termination = Termination::Diverged;
                return Err(NewtonError::Diverged {
                    iters: k,
                    residual: res,
                });
            }
            if opts.stall_iters > 0 && slow_iters >= opts.stall_iters {
                report.termination = Termination::Stalled;
                return Err(NewtonError::NotConverged {
                    iters: k,
                    residual: res,
                });
            }
            if cuts == 0 && norm(&ws.du) <= opts.step_tol * (1.0 + norm(u)) {
                report.termination = Termination::StepTolerance;
                let small = opts.abs_tol.sqrt().max(opts.rel_tol.sqrt() * r0);
                return if res <= small {
                    Ok(())
                } else {
                    Err(NewtonError::NotConverged {
                        iters: k,
                        residual: res,
                    })
                };
            }
        }
        report.termination = Termination::MaxIters;
        Err(NewtonError::NotConverged {
            iters: report.iterations,
            residual: res,
        })
    }

    /// The last report (also after a failed solve).
    pub fn report(&self) -> &NewtonReport {
        &self.report
    }

    /// The linear solver (for its statistics and flop counts).
    pub fn linear_solver(&self) -> &LinearSolver {
        &self.linear
    }

    /// Make the next iteration factorize a fresh Jacobian even when the reuse rule would keep
    /// the held factorization (e.g. the caller changed the equations' coefficients); counted in
    /// [`NewtonReport::refactorizations`].
    pub fn refresh_factorization(&mut self) {
        self.held.refresh();
    }

    /// Chooses the precision of the factorizations ([`LinearSolver::set_precision`]; allocates
    /// the mixed-precision buffers once, here).
    pub fn set_precision(&mut self, precision: FactorPrecision) {
        self.linear.set_precision(precision);
        self.held.discard();
    }

    /// Threads for the Cholesky factorizations ([`LinearSolver::set_threads`]: the same bits
    /// for any count; 1 is sequential, the default).
    pub fn set_threads(&mut self, threads: usize) {
        self.linear.set_threads(threads);
    }

    /// The current options.
    pub fn options(&self) -> &NewtonOptions {
        &self.options
    }

    /// Mutable options (takes effect at the next solve; raising `max_iters` may allocate once).
    pub fn options_mut(&mut self) -> &mut NewtonOptions {
        &mut self.options
    }
}
