//! What a Newton solve reports: why it stopped, the per-iteration state given to an observer,
//! the per-solve counters.

use crate::FactorizationKind;

/// Why the Newton iteration stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Termination {
    /// The residual met `abs_tol` or `rel_tol`.
    Converged,
    /// A full Newton step was below `step_tol`; success only if the residual is also small (see `solve`).
    StepTolerance,
    /// `max_iters` iterations were performed without convergence.
    MaxIters,
    /// [`NewtonOptions::stall_iters`](crate::NewtonOptions::stall_iters) consecutive iterations each removed less than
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
    /// contraction, a diverging or damped iteration, age, or [`NewtonSolver::refresh_factorization`](crate::NewtonSolver::refresh_factorization)).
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
    /// An empty report whose residual history holds `capacity` entries without reallocating.
    pub(crate) fn new(capacity: usize) -> Self {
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

    /// Clears the report for a new solve (keeps the history's capacity).
    pub(crate) fn reset(&mut self) {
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

/// Observer that does nothing (used by [`NewtonSolver::solve`](crate::NewtonSolver::solve)).
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl NewtonObserver for NoObserver {
    fn observe_iter(&mut self, _state: &NewtonState) {}
}
