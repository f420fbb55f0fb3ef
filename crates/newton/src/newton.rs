//! Newton-Raphson with a backtracking Armijo line search on a fixed-pattern sparse Jacobian.

use crate::line_search::{ArmijoTest, RecentMerits, Step};
use crate::reuse::HeldFactorization;
use crate::shift::HessianShift;
use crate::{
    FactorPrecision, FactorizationKind, LinearSolver, NewtonError, NewtonObserver, NewtonOptions,
    NewtonReport, NewtonState, NoObserver, NonlinearProblem, Termination, STALL_RATE,
};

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

/// What carries from one Newton iteration to the next within a solve.
struct Iterate {
    /// Residual 2-norm at the initial guess.
    r0: f64,
    /// Residual 2-norm at the current iterate.
    res: f64,
    /// The problem's merit at the current iterate, when it gives a finite one.
    custom_merit: Option<f64>,
    /// Consecutive iterations each slower than [`STALL_RATE`].
    slow_iters: usize,
    /// Default merits of the latest iterates (nonmonotone line search).
    recent: RecentMerits,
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

/// `a . b`.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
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

    /// The Newton iteration: from the initial residual, each iteration takes a direction
    /// ([`reused_step`](Self::reused_step) or [`direction`](Self::direction)), a step along it
    /// ([`line_search`](Self::line_search)), [`accept`](Self::accept)s it and tests
    /// [`termination`](Self::termination).
    fn run<P: NonlinearProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        u: &mut [f64],
        observer: &mut dyn NewtonObserver,
    ) -> Result<(), NewtonError> {
        self.check_dims(problem, u)?;
        self.held.begin_solve(self.options.reuse);
        let Some(mut it) = self.start(problem, u, observer)? else {
            return Ok(());
        };
        for k in 1..=self.options.max_iters {
            self.report.iterations = k;
            let step = if self.reused_step(problem, u, k, it.res)? {
                Step::FULL
            } else {
                // The Levenberg-Marquardt shift applies to iterations minimizing a custom merit.
                let shifting = self.options.hessian_shift && it.custom_merit.is_some();
                let negative = self.direction(problem, u, k, shifting)?;
                let step = self.line_search(problem, u, k, &it)?;
                if shifting {
                    // A cut step: the model H + mu D was trusted too far; a full one: less shift.
                    if step.cuts > 0 {
                        self.shift.raise(negative);
                    } else {
                        self.shift.lower();
                    }
                }
                step
            };
            self.accept(problem, u, k, (&mut it, &step), observer);
            if let Some(end) = self.termination(k, &it, step.cuts, u) {
                return end;
            }
        }
        self.report.termination = Termination::MaxIters;
        Err(NewtonError::NotConverged {
            iters: self.report.iterations,
            residual: it.res,
        })
    }

    /// Evaluates and observes the initial residual; `None` when the initial guess already
    /// converged (the report says so), else the state of the iteration.
    fn start<P: NonlinearProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        u: &[f64],
        observer: &mut dyn NewtonObserver,
    ) -> Result<Option<Iterate>, NewtonError> {
        let opts = &self.options;
        let ws = &mut self.ws;
        problem.residual(u, &mut ws.r);
        self.report.residual_evals += 1;
        let r0 = norm(&ws.r);
        if !r0.is_finite() {
            return Err(NewtonError::NonFiniteResidual { iter: 0 });
        }
        self.report.residual_history.push(r0);
        observer.observe_iter(&NewtonState {
            iter: 0,
            residual: r0,
            prev_residual: r0,
            step_length: 1.0,
            cuts: 0,
        });
        if r0 <= opts.abs_tol && opts.min_iters == 0 || r0 == 0.0 {
            self.report.termination = Termination::Converged;
            return Ok(None);
        }
        if opts.hessian_shift {
            ws.problem_metric = problem.shift_metric(&mut ws.metric)
                && ws.metric.iter().all(|&d| d > 0.0 && d.is_finite());
        }
        Ok(Some(Iterate {
            r0,
            res: r0,
            // Merit at the current iterate: the problem's if it provides one, else 0.5 |r|^2.
            custom_merit: problem.merit(u, &ws.r).filter(|m| m.is_finite()),
            slow_iters: 0,
            recent: RecentMerits::new(opts.nonmonotone_memory),
        }))
    }

    /// With a held factorization: its full step into `u_trial`, `r_trial`, and true when it
    /// reduces the residual below `res`. A reused factorization gives an inexact Newton
    /// direction: otherwise the trial is discarded and this iteration is redone with a fresh
    /// factorization (docs/newton.md, refresh rule).
    fn reused_step<P: NonlinearProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        u: &[f64],
        k: usize,
        res: f64,
    ) -> Result<bool, NewtonError> {
        if self.held.needs_factorization(self.options.reuse) {
            return Ok(false);
        }
        let (ws, report) = (&mut self.ws, &mut self.report);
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
            return Ok(true);
        }
        report.rejected_reuses += 1;
        self.held.refresh();
        Ok(false)
    }

    /// The Newton direction `du = -J^-1 r` from a fresh Jacobian, shifted (`J + mu D`, `mu`
    /// raised until `du` descends) when `shifting`; returns `max(0, max_i(-J_ii / D_i))`, the
    /// shift's lower bound (0 without shift).
    fn direction<P: NonlinearProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        u: &[f64],
        k: usize,
        shifting: bool,
    ) -> Result<f64, NewtonError> {
        let (ws, report) = (&mut self.ws, &mut self.report);
        ws.jac_values.fill(0.0);
        problem.jacobian(u, &mut ws.jac_values);
        let negative = if shifting { save_diagonal(ws) } else { 0.0 };
        let mut refresh = self.held.is_refresh(self.options.reuse);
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
                return Ok(negative);
            }
            report.shift_raises += 1;
        }
    }

    /// Backtracking (halving) Armijo search along `du` from `u`, on the custom merit when `du`
    /// descends it, else on `0.5 |r|^2` against the largest recent merit (nonmonotone); the
    /// accepted trial is left in `u_trial`, `r_trial`.
    fn line_search<P: NonlinearProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        u: &[f64],
        k: usize,
        it: &Iterate,
    ) -> Result<Step, NewtonError> {
        let opts = &self.options;
        let (ws, report) = (&mut self.ws, &mut self.report);
        let test = ArmijoTest::new((it.custom_merit, &it.recent), it.res, (&ws.r, &ws.du), opts);
        let use_custom = test.uses_custom();
        let (mut t, mut cuts, mut trial_merit) = (1.0f64, 0usize, f64::NAN);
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
                if test.accepts(trial_merit, rt, it.res, t) {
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
        Ok(Step {
            t,
            cuts,
            use_custom,
            trial_merit,
        })
    }

    /// Moves `u` to the trial point of `step`, updates the iteration state `it` (residual,
    /// slow iterations, merits) and the report, and observes iteration `k`.
    fn accept<P: NonlinearProblem + ?Sized>(
        &mut self,
        problem: &mut P,
        u: &mut [f64],
        k: usize,
        (it, step): (&mut Iterate, &Step),
        observer: &mut dyn NewtonObserver,
    ) {
        let ws = &mut self.ws;
        u.copy_from_slice(&ws.u_trial);
        core::mem::swap(&mut ws.r, &mut ws.r_trial);
        let prev = it.res;
        it.res = norm(&ws.r);
        let res = it.res;
        self.held.after_iteration(res / prev, step.cuts);
        // A crawl: each iteration removes less than 1 - STALL_RATE of the residual.
        it.slow_iters = if res > STALL_RATE * prev {
            it.slow_iters + 1
        } else {
            0
        };
        it.custom_merit = if step.use_custom {
            Some(step.trial_merit).filter(|m| m.is_finite())
        } else {
            problem.merit(u, &ws.r).filter(|m| m.is_finite())
        };
        it.recent.push(0.5 * res * res);
        self.report.residual_history.push(res);
        observer.observe_iter(&NewtonState {
            iter: k,
            residual: res,
            prev_residual: prev,
            step_length: step.t,
            cuts: step.cuts,
        });
    }

    /// After iteration `k` (`cuts` its halvings): the end of the solve if the residual met a
    /// tolerance, diverged or stalled, or the full step fell below `step_tol`; `None` to go on.
    fn termination(
        &mut self,
        k: usize,
        it: &Iterate,
        cuts: usize,
        u: &[f64],
    ) -> Option<Result<(), NewtonError>> {
        let opts = &self.options;
        let (res, r0) = (it.res, it.r0);
        let not_converged = NewtonError::NotConverged {
            iters: k,
            residual: res,
        };
        let (termination, result) =
            if k >= opts.min_iters && (res <= opts.abs_tol || res <= opts.rel_tol * r0) {
                (Termination::Converged, Ok(()))
            } else if res > opts.divergence_factor * r0 {
                let diverged = NewtonError::Diverged {
                    iters: k,
                    residual: res,
                };
                (Termination::Diverged, Err(diverged))
            } else if opts.stall_iters > 0 && it.slow_iters >= opts.stall_iters {
                (Termination::Stalled, Err(not_converged))
            } else if cuts == 0 && norm(&self.ws.du) <= opts.step_tol * (1.0 + norm(u)) {
                let small = opts.abs_tol.sqrt().max(opts.rel_tol.sqrt() * r0);
                let result = if res <= small {
                    Ok(())
                } else {
                    Err(not_converged)
                };
                (Termination::StepTolerance, result)
            } else {
                return None;
            };
        self.report.termination = termination;
        Some(result)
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
