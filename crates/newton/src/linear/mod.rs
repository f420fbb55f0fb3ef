//! Sparse direct linear solver on a fixed pattern: symbolic analysis once, numeric
//! factorization and solves many times without heap allocation. [`LinearSolver`] dispatches
//! (the `LL^T -> LDL^T -> LU` and `f32 -> f64` fallbacks, the counters) over one factor type
//! per file: `cholesky.rs`, `lu.rs`, `mixed_refinement.rs`.

mod cholesky;
mod columns;
mod csc;
mod iterative;
mod kind;
mod lu;
mod mixed_refinement;
mod ordering;
mod scratch;
mod stats;

use faer::dyn_stack::MemBuffer;
use faer::Par;

use crate::{NewtonError, SparsePattern};
pub use cholesky::LDLT_PIVOT_TOL;
use cholesky::{CholeskyFactor, LltAttempt};
use csc::CscPattern;
pub use iterative::REFINEMENT_CONTRACTION;
use iterative::{norm_inf, IterWork, Refinement};
pub use kind::{FactorPrecision, FactorizationKind, MatrixKind, MIXED_MIN_FLOPS};
use lu::LuFactor;
pub use lu::LU_PIVOT_TOL_PER_DIM;
use mixed_refinement::MixedRefinement;
pub use mixed_refinement::{
    MAX_REFINEMENT_STEPS, MIXED_BACKWARD_ERROR_TARGET, MIXED_BACKWARD_ERROR_TOL,
};
pub use ordering::{nested_dissection, Ordering, ND_LEAF};
use scratch::Scratch;
pub use stats::LinearSolverStats;

/// Sparse direct linear solver with reused symbolic analysis and allocation-free factorize/solve.
///
/// * `SymmetricPositiveDefinite`: Cholesky symbolic analysis (AMD ordering) at construction;
///   `factorize` tries `LL^T`, then `LDL^T` (same symbolic structure, no regularization), then
///   LU. Only the **lower triangle** (`row >= col`) of the values is read by `LL^T`/`LDL^T`; the
///   LU fallback reads the full matrix, so the pattern must hold the full symmetric pattern.
///   faer picks simplicial or supernodal Cholesky from its flop/nnz ratio
///   ([`cholesky_is_supernodal`](Self::cholesky_is_supernodal)).
/// * `General`: LU with partial pivoting. The symbolic analysis at construction computes the
///   COLAMD column ordering, the column elimination tree and column counts of `A^T A`, applies
///   faer's flop-ratio heuristic (the one of `lu::factorize_symbolic_lu`) to choose **simplicial**
///   (small or very sparse factors) or **supernodal** LU ([`lu_is_supernodal`](Self::lu_is_supernodal)),
///   and for supernodal builds the supernode partition and the pattern of `A^T` with a slot map,
///   so that each factorization only gathers the transposed values (O(nnz)).
///
/// The LU structures of an SPD solver are built lazily the first time a fallback reaches LU and
/// are kept afterwards. All scratch memory lives in one `MemBuffer` sized at set-up (and grown
/// once when the lazy LU is built), so after the first factorization of each kind `factorize`
/// and `solve_in_place` do not touch the heap, with two exceptions inside faer:
///
/// * simplicial and supernodal LU keep their L/U storage in `Vec`s that grow when a new pivot
///   sequence creates more fill than any earlier factorization; they never shrink, so this stops
///   at the high-water mark;
/// * faer 0.24.4's supernodal numeric LU (`factorize_supernodal_numeric_lu`) allocates
///   `1 + 3 k` small buffers on **every** call (`k` = supernodes with a contribution block) and has
///   no way to take that memory from the caller. The count is constant per call (see
///   `tests/no_alloc.rs`); its solves do not allocate.
///
/// The supernodal LU's pivot test is a probe solve ([`LU_PIVOT_TOL_PER_DIM`]).
///
/// ```
/// use timestep_newton::{LinearSolver, MatrixKind, FactorizationKind, SparsePattern};
/// // [[4, 1], [1, 3]] in slot order (column-major, rows sorted)
/// let p = SparsePattern::from_entries(2, &[(0, 0), (1, 0), (0, 1), (1, 1)])?;
/// let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite)?;
/// assert_eq!(ls.factorize(&[4.0, 1.0, 1.0, 3.0])?, FactorizationKind::Llt);
/// let mut x = [1.0, 2.0];
/// ls.solve_in_place(&mut x)?;
/// assert!((4.0 * x[0] + x[1] - 1.0).abs() < 1e-14 && (x[0] + 3.0 * x[1] - 2.0).abs() < 1e-14);
/// # Ok::<(), timestep_newton::NewtonError>(())
/// ```
pub struct LinearSolver {
    pattern: CscPattern,
    kind: MatrixKind,
    /// The `f64` Cholesky factor (SPD solvers).
    cholesky: Option<CholeskyFactor>,
    /// The LU factor (General solvers; SPD solvers from their first fallback to LU on).
    lu: Option<LuFactor>,
    /// The `f32` factor (`set_precision(Mixed)` on an SPD solver).
    mixed: Option<MixedRefinement>,
    scratch: Scratch,
    last: Option<FactorizationKind>,
    /// True when the last `factorize` produced the `f32` factor (solves refine).
    mixed_active: bool,
    /// Set after the first failed LL^T: later SPD factorizations start at LDL^T.
    ldlt_first: bool,
    stats: LinearSolverStats,
    precision: FactorPrecision,
    work: IterWork,
    /// Parallelism of faer's dense kernels.
    par: Par,
    /// Right-hand sides the scratch memory holds room for ([`LinearSolver::reserve_columns`]).
    rhs_columns: usize,
}

impl core::fmt::Debug for LinearSolver {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("LinearSolver")
            .field("n", &self.pattern.n)
            .field("nnz", &self.pattern.nnz())
            .field("kind", &self.kind)
            .field("last", &self.last)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

fn symbolic_err(_: faer::sparse::FaerError) -> NewtonError {
    NewtonError::SymbolicAnalysis {
        detail: "faer symbolic analysis failed (out of memory or index overflow)",
    }
}

/// `rhs <- A^-1 rhs` for the `n x ncols` column-major `rhs` with the `f64` factor `kind`, each
/// column with the bits of a one-column solve.
fn solve_f64(
    kind: FactorizationKind,
    cholesky: Option<&CholeskyFactor>,
    lu: Option<&LuFactor>,
    rhs: &mut [f64],
    ncols: usize,
    mem: &mut MemBuffer,
) {
    match kind {
        FactorizationKind::Lu => lu.expect("LU state").solve(rhs, ncols, mem),
        FactorizationKind::Llt | FactorizationKind::Ldlt => cholesky
            .expect("Cholesky state")
            .solve(kind == FactorizationKind::Ldlt, rhs, ncols, mem),
    }
}

/// [`NewtonError::SingularJacobian`] at the first non-finite entry of the solution `x`
/// (`index` its row, for `n`-row columns).
fn check_solution(x: &[f64], n: usize) -> Result<(), NewtonError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(NewtonError::SingularJacobian {
            iter: 0,
            index: index % n,
            detail: "linear solve produced a non-finite value",
        }),
        None => Ok(()),
    }
}

impl LinearSolver {
    /// Builds the solver for `pattern`: symbolic analysis now (Cholesky for SPD, LU for General).
    ///
    /// Errors: [`NewtonError::EmptyPattern`] for an empty pattern,
    /// [`NewtonError::PatternNotSymmetric`] if `kind` is SPD and the pattern is not structurally symmetric.
    pub fn new(pattern: &SparsePattern, kind: MatrixKind) -> Result<Self, NewtonError> {
        Self::with_ordering(pattern, kind, &Ordering::Amd)
    }

    /// As [`new`](Self::new) with the fill-reducing `ordering` of the Cholesky analysis
    /// (ignored by a General solver, whose LU uses COLAMD).
    ///
    /// Errors: those of `new`, and [`NewtonError::DimensionMismatch`] /
    /// [`NewtonError::InvalidOrdering`] for an ordering that does not fit the pattern.
    pub fn with_ordering(
        pattern: &SparsePattern,
        kind: MatrixKind,
        ordering: &Ordering,
    ) -> Result<Self, NewtonError> {
        let n = pattern.dim();
        if n == 0 || pattern.nnz() == 0 {
            return Err(NewtonError::EmptyPattern);
        }
        let mut this = Self {
            pattern: CscPattern::new(pattern, kind),
            kind,
            cholesky: None,
            lu: None,
            mixed: None,
            scratch: Scratch::new(),
            last: None,
            mixed_active: false,
            ldlt_first: false,
            stats: LinearSolverStats::default(),
            precision: FactorPrecision::Double,
            work: IterWork::new(n),
            par: Par::Seq,
            rhs_columns: 1,
        };
        match kind {
            MatrixKind::SymmetricPositiveDefinite => {
                if let Some((row, col)) = pattern.first_asymmetric_entry() {
                    return Err(NewtonError::PatternNotSymmetric { row, col });
                }
                let (col_ptr, row_idx) = (&this.pattern.col_ptr, &this.pattern.row_idx);
                let perm = ordering::permutation(ordering, n, col_ptr, row_idx)?;
                let cholesky = CholeskyFactor::new(&this.pattern, perm)?;
                this.stats.symbolic_analyses += 1;
                this.scratch
                    .grow(cholesky.scratch(this.par, this.rhs_columns));
                this.cholesky = Some(cholesky);
            }
            MatrixKind::General => this.build_lu()?,
        }
        Ok(this)
    }

    /// The LU symbolic analysis (at set-up for General, at the first fallback for SPD).
    fn build_lu(&mut self) -> Result<(), NewtonError> {
        let mirror = self.kind == MatrixKind::SymmetricPositiveDefinite;
        let lu = LuFactor::new(&self.pattern, mirror)?;
        self.stats.symbolic_analyses += 1;
        self.scratch.grow(lu.scratch(self.rhs_columns));
        self.lu = Some(lu);
        Ok(())
    }

    /// Matrix dimension.
    pub fn dim(&self) -> usize {
        self.pattern.n
    }

    /// Number of pattern entries (required length of the `values` slice).
    pub fn nnz(&self) -> usize {
        self.pattern.nnz()
    }

    /// Which kind of matrix this solver was built for.
    pub fn matrix_kind(&self) -> MatrixKind {
        self.kind
    }

    /// `Some(true)` if faer chose its supernodal Cholesky for this pattern, `Some(false)` for simplicial, `None` for General.
    pub fn cholesky_is_supernodal(&self) -> Option<bool> {
        self.cholesky.as_ref().map(CholeskyFactor::is_supernodal)
    }

    /// `Some(true)` if the LU symbolic analysis chose faer's supernodal LU, `Some(false)` for
    /// simplicial, `None` while no LU analysis exists (an SPD solver that never fell back to LU).
    pub fn lu_is_supernodal(&self) -> Option<bool> {
        self.lu.as_ref().map(LuFactor::is_supernodal)
    }

    /// The factorization used by the last successful `factorize`, `None` before the first one or after a failure.
    pub fn last_factorization(&self) -> Option<FactorizationKind> {
        self.last
    }

    /// Numeric factorization of the matrix with `values` in the pattern's slot order.
    ///
    /// Errors: [`NewtonError::DimensionMismatch`] if `values.len() != nnz`,
    /// [`NewtonError::NonFiniteJacobian`] if any value is NaN/inf,
    /// [`NewtonError::SingularJacobian`] if every applicable factorization fails (LU: no pivot
    /// candidate, a pivot `|u_jj| <= n eps max|A|`, or non-finite factors). The `iter` field of
    /// these errors is 0; the Newton solver fills in its iteration.
    pub fn factorize(&mut self, values: &[f64]) -> Result<FactorizationKind, NewtonError> {
        // (After one LL^T failure, SPD factorizations start at LDL^T: see `prefer_llt`.)
        self.last = None;
        self.mixed_active = false;
        let result = if self.mixed.is_some() && self.precision == FactorPrecision::Mixed {
            self.factorize_mixed(values)
        } else {
            self.factorize_double(values)
        };
        self.record_factorization(&result);
        result
    }

    /// Counts a factorization outcome and remembers its kind for the solves.
    fn record_factorization(&mut self, result: &Result<FactorizationKind, NewtonError>) {
        match *result {
            Ok(kind) => {
                self.last = Some(kind);
                self.stats.factorizations += 1;
                if kind == FactorizationKind::Lu {
                    self.stats.lu_factorizations += 1;
                }
            }
            Err(_) => self.stats.failed_factorizations += 1,
        }
    }

    /// Chooses the factorization precision; takes effect at the next `factorize`.
    ///
    /// `Mixed` allocates its buffers (an `f32` copy of the matrix and of the factor, an `f64`
    /// copy of the matrix) here, once; a General solver keeps `f64` (LU has no mixed path).
    pub fn set_precision(&mut self, precision: FactorPrecision) {
        let precision = match precision {
            FactorPrecision::Auto => match &self.cholesky {
                Some(c) if c.flops() >= MIXED_MIN_FLOPS => FactorPrecision::Mixed,
                _ => FactorPrecision::Double,
            },
            p => p,
        };
        self.precision = precision;
        if precision == FactorPrecision::Mixed && self.mixed.is_none() {
            if let Some(c) = &self.cholesky {
                let mixed = MixedRefinement::new(&self.pattern, c);
                self.scratch.grow(MixedRefinement::scratch(c, self.par));
                self.mixed = Some(mixed);
            }
        }
    }

    /// Threads for faer's dense supernodal kernels of the Cholesky factorizations
    /// (`Par::rayon(threads)`; 0 or 1 = sequential, the default). Solves and LU stay
    /// sequential: with `Par::rayon(2)` faer's triangular solves changed the last bits of 5 of
    /// 12,288 entries on cloth-64, while the factorizations give the same bits at 1 and 2
    /// threads (`tests/threads.rs`). Grows the scratch buffer here, once. Without the crate's
    /// `parallel` feature every count means one thread.
    pub fn set_threads(&mut self, threads: usize) {
        #[cfg(feature = "parallel")]
        let par = if threads <= 1 {
            Par::Seq
        } else {
            Par::rayon(threads)
        };
        #[cfg(not(feature = "parallel"))]
        let par = {
            let _ = threads;
            Par::Seq
        };
        self.par = par;
        if let Some(c) = &self.cholesky {
            self.scratch.grow(c.scratch(self.par, self.rhs_columns));
            if self.mixed.is_some() {
                self.scratch.grow(MixedRefinement::scratch(c, self.par));
            }
        }
    }

    /// Threads set by [`set_threads`](Self::set_threads) (1 when sequential).
    pub fn threads(&self) -> usize {
        match self.par {
            Par::Seq => 1,
            #[cfg(feature = "parallel")]
            Par::Rayon(n) => n.get(),
        }
    }

    /// The precision chosen by [`set_precision`](Self::set_precision) (`Auto` resolved).
    pub fn precision(&self) -> FactorPrecision {
        self.precision
    }

    /// True when the last `factorize` kept an `f32` factor (mixed precision, no fallback).
    pub fn factor_is_f32(&self) -> bool {
        self.mixed_active
    }

    /// `f32` `LL^T` of an SPD matrix, or the `f64` chain when it fails (counted).
    fn factorize_mixed(&mut self, values: &[f64]) -> Result<FactorizationKind, NewtonError> {
        self.pattern.check_values(values)?;
        if !self.ldlt_first {
            let c = self.cholesky.as_ref().expect("Cholesky state");
            let m = self.mixed.as_mut().expect("mixed state");
            m.store_matrix(values);
            if m.try_factorize(&self.pattern, c, self.par, &mut self.scratch.mem) {
                self.stats.last_factor_flops = c.flops();
                self.mixed_active = true;
                self.stats.mixed_factorizations += 1;
                return Ok(FactorizationKind::Llt);
            }
        }
        self.stats.f64_fallbacks += 1;
        self.factorize_double(values)
    }

    /// The `f64` chain: `LL^T`, `LDL^T`, LU for SPD; LU for General.
    fn factorize_double(&mut self, values: &[f64]) -> Result<FactorizationKind, NewtonError> {
        let max_abs = self.pattern.check_values(values)?;
        if self.kind == MatrixKind::SymmetricPositiveDefinite {
            let mem = &mut self.scratch.mem;
            let c = self
                .cholesky
                .as_mut()
                .expect("SPD solver has a Cholesky symbolic");
            if !self.ldlt_first {
                let attempt = c.try_llt(&self.pattern, values, self.par, mem);
                if attempt != LltAttempt::NotPositiveDefinite {
                    self.stats.last_factor_flops = c.flops();
                }
                if attempt == LltAttempt::Factored {
                    return Ok(FactorizationKind::Llt);
                }
                self.stats.llt_failures += 1;
                // Indefinite once (compressed springs): start at LDL^T from now on rather
                // than paying for a failed LL^T on every call.
                self.ldlt_first = true;
            }
            if c.try_ldlt(&self.pattern, values, max_abs, self.par, mem) {
                self.stats.last_factor_flops = c.flops();
                return Ok(FactorizationKind::Ldlt);
            }
            self.stats.ldlt_failures += 1;
            if self.lu.is_none() {
                self.build_lu()?;
            }
        }
        let lu = self.lu.as_mut().expect("LU state");
        let flops = lu.factorize(&self.pattern, values, max_abs, &mut self.scratch.mem)?;
        self.stats.last_factor_flops = flops;
        Ok(FactorizationKind::Lu)
    }

    /// Solves `A x = rhs` in place with the factorization computed by the last
    /// [`factorize`](Self::factorize) (no refactorization: factor once, solve many times);
    /// does not allocate. With an `f32` factor (mixed precision) the solve refines in `f64`
    /// to a componentwise backward error of [`MIXED_BACKWARD_ERROR_TARGET`] (or
    /// [`MIXED_BACKWARD_ERROR_TOL`] once refinement stops contracting) and, if refinement stalls, refactorizes the same matrix in
    /// `f64` (counted in [`LinearSolverStats::f64_fallbacks`]; later solves then use that factor).
    ///
    /// Errors: [`NewtonError::NotFactorized`] without a successful factorization,
    /// [`NewtonError::DimensionMismatch`] for a wrong length, [`NewtonError::SingularJacobian`]
    /// if the solution is not finite.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) -> Result<(), NewtonError> {
        let n = self.pattern.n;
        NewtonError::check_len("right-hand side", n, rhs.len())?;
        let kind = self.last.ok_or(NewtonError::NotFactorized)?;
        if self.mixed_active {
            self.solve_mixed(rhs)?;
        } else {
            self.solve_direct(kind, rhs, 1);
        }
        check_solution(rhs, n)?;
        self.stats.solves += 1;
        Ok(())
    }

    /// `rhs <- A^-1 rhs` for the `n x ncols` column-major `rhs` with the `f64` factorization
    /// `kind`, each column with the bits of a one-column solve (no checks, no counting).
    fn solve_direct(&mut self, kind: FactorizationKind, rhs: &mut [f64], ncols: usize) {
        let (cholesky, lu) = (self.cholesky.as_ref(), self.lu.as_ref());
        solve_f64(kind, cholesky, lu, rhs, ncols, &mut self.scratch.mem);
    }

    /// Mixed-precision solve of `A x = rhs` with the `f32` factor; falls back to an `f64`
    /// factorization of the same matrix when refinement stalls.
    fn solve_mixed(&mut self, rhs: &mut [f64]) -> Result<(), NewtonError> {
        let c = self.cholesky.as_ref().expect("Cholesky state");
        let m = self.mixed.as_mut().expect("mixed state");
        let outcome = m.solve(&self.pattern, c, &mut self.work, rhs, &mut self.scratch.mem);
        match outcome {
            Refinement::Converged(steps) => {
                self.stats.linear_iterations += steps;
                Ok(())
            }
            Refinement::Stalled(steps) => {
                self.stats.linear_iterations += steps;
                self.stats.f64_fallbacks += 1;
                self.mixed_active = false;
                self.last = None;
                let a = m.take_matrix();
                let result = self.factorize_double(&a);
                self.record_factorization(&result);
                let result = result.map(|kind| {
                    rhs.copy_from_slice(&self.work.b);
                    self.solve_direct(kind, rhs, 1);
                });
                self.mixed.as_mut().expect("mixed state").restore_matrix(a);
                result
            }
        }
    }

    /// Solves `A x = rhs` in place for the matrix `values` (slot order; the lower triangle for
    /// SPD) by an iteration preconditioned with the **last factorization**, which may be of
    /// another matrix (an earlier step's) or in `f32`: conjugate gradient for an SPD solver,
    /// Richardson iteration `x += M^-1 (b - A x)` for a general one. Starts from `x = 0`, stops
    /// when `|b - A x|_2 <= tol |b|_2` (CG) or `|b - A x|_inf <= tol |b|_inf` (Richardson).
    /// Returns the iterations (applications of the factor); they are added to
    /// [`LinearSolverStats::linear_iterations`].
    /// Does not allocate.
    ///
    /// Errors: [`NewtonError::NotFactorized`], [`NewtonError::DimensionMismatch`],
    /// [`NewtonError::NonFiniteJacobian`] for a non-finite value, and
    /// [`NewtonError::LinearNotConverged`] when `max_iters` iterations do not reach `tol` or
    /// the iteration breaks down (`rhs` then holds the last iterate).
    pub fn solve_preconditioned(
        &mut self,
        values: &[f64],
        rhs: &mut [f64],
        tol: f64,
        max_iters: usize,
    ) -> Result<usize, NewtonError> {
        NewtonError::check_len("matrix values (nnz)", self.nnz(), values.len())?;
        NewtonError::check_len("right-hand side", self.pattern.n, rhs.len())?;
        let kind = self.last.ok_or(NewtonError::NotFactorized)?;
        self.pattern.check_values(values)?;
        self.work.b.copy_from_slice(rhs);
        let iters = self.iterate_preconditioned(kind, values, rhs, (tol, max_iters));
        let (Ok(k) | Err(k)) = iters;
        self.stats.linear_iterations += k;
        match iters {
            Ok(k) => {
                self.stats.solves += 1;
                Ok(k)
            }
            Err(k) => {
                let work = &mut self.work;
                let residual = self.pattern.residual(values, rhs, &work.b, &mut work.r);
                Err(NewtonError::LinearNotConverged {
                    iters: k,
                    residual: residual / norm_inf(&work.b).max(f64::MIN_POSITIVE),
                })
            }
        }
    }

    /// CG (SPD) or Richardson (General) for `b = work.b` preconditioned with the current factor
    /// (`f32` when the last `factorize` kept one, else the `f64` factor `kind`);
    /// `Ok(iterations)` or `Err(iterations)`.
    fn iterate_preconditioned(
        &mut self,
        kind: FactorizationKind,
        values: &[f64],
        x: &mut [f64],
        (tol, max_iters): (f64, usize),
    ) -> Result<usize, usize> {
        let (cholesky, lu, mem) = (
            self.cholesky.as_ref(),
            self.lu.as_ref(),
            &mut self.scratch.mem,
        );
        let (mixed, f32_factor) = (&mut self.mixed, self.mixed_active);
        let apply = |z: &mut [f64]| {
            if f32_factor {
                let m = mixed.as_mut().expect("mixed state");
                m.apply(cholesky.expect("Cholesky state"), z, mem);
            } else {
                solve_f64(kind, cholesky, lu, z, 1, mem);
            }
        };
        let limits = (tol, max_iters);
        iterative::preconditioned(&self.pattern, values, &mut self.work, x, limits, apply)
    }

    /// Try LL^T first again (after an indefinite matrix made the solver start at LDL^T).
    pub fn prefer_llt(&mut self) {
        self.ldlt_first = false;
    }

    /// Lifetime counters (factorizations, fallbacks, solves, symbolic analyses, last flop estimate).
    pub fn stats(&self) -> &LinearSolverStats {
        &self.stats
    }

    /// Flops of a Cholesky factorization (`sum_j c_j^2`, see [`factor_flops`](Self::factor_flops))
    /// fixed by the symbolic analysis and its ordering; `None` for a General solver.
    pub fn cholesky_flops(&self) -> Option<f64> {
        self.cholesky.as_ref().map(CholeskyFactor::flops)
    }

    /// Flop estimate of the last successful numeric factorization, for a GFLOP/s figure.
    ///
    /// * `LL^T` / `LDL^T`: `sum_j c_j^2` where `c_j` is the number of stored entries in column `j`
    ///   of `L` (diagonal included); fixed by the symbolic analysis.
    /// * simplicial LU: `sum_k (l_k + 2 l_k u_k)` with `l_k` / `u_k` the off-diagonal entries of
    ///   column `k` of `L` / row `k` of `U`, from the factors actually produced (dense: `2n^3/3`);
    /// * supernodal LU: the same formula for LU **without** row interchanges on the structure of
    ///   `A + A^T` in the COLAMD column order (from a simplicial Cholesky symbolic analysis done once
    ///   at set-up); exact for structurally symmetric, diagonally dominant matrices, an estimate
    ///   otherwise (pivoting adds fill; faer's relaxed supernodes also compute explicit zeros).
    ///
    /// 0 before the first factorization.
    pub fn factor_flops(&self) -> f64 {
        self.stats.last_factor_flops
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense_pattern(n: usize) -> SparsePattern {
        let e: Vec<_> = (0..n).flat_map(|j| (0..n).map(move |i| (i, j))).collect();
        SparsePattern::from_entries(n, &e).unwrap()
    }

    #[test]
    fn cholesky_reads_lower_triangle_only() {
        let p = dense_pattern(2);
        let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
        // lower triangle of [[4, 1], [1, 3]]; the upper (0,1) slot holds garbage
        let vals = [4.0, 1.0, 1e6, 3.0];
        assert_eq!(ls.factorize(&vals).unwrap(), FactorizationKind::Llt);
        let mut x = [1.0, 2.0];
        ls.solve_in_place(&mut x).unwrap();
        assert!((4.0 * x[0] + x[1] - 1.0).abs() < 1e-13);
        assert!((x[0] + 3.0 * x[1] - 2.0).abs() < 1e-13);
    }

    #[test]
    fn asymmetric_pattern_rejected_for_spd() {
        let p = SparsePattern::from_entries(2, &[(0, 0), (1, 0), (1, 1)]).unwrap();
        assert_eq!(
            LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap_err(),
            NewtonError::PatternNotSymmetric { row: 1, col: 0 }
        );
        assert!(LinearSolver::new(&p, MatrixKind::General).is_ok());
    }

    #[test]
    fn solve_before_factorize_and_wrong_lengths() {
        let p = dense_pattern(2);
        let mut ls = LinearSolver::new(&p, MatrixKind::General).unwrap();
        assert_eq!(
            ls.solve_in_place(&mut [1.0, 2.0]),
            Err(NewtonError::NotFactorized)
        );
        assert!(matches!(
            ls.factorize(&[1.0; 3]),
            Err(NewtonError::DimensionMismatch {
                expected: 4,
                found: 3,
                ..
            })
        ));
        ls.factorize(&[2.0, 0.0, 0.0, 2.0]).unwrap();
        assert!(matches!(
            ls.solve_in_place(&mut [1.0; 3]),
            Err(NewtonError::DimensionMismatch {
                expected: 2,
                found: 3,
                ..
            })
        ));
    }

    #[test]
    fn flops_of_dense_lu() {
        // dense 3x3 without interchanges: l = u = 2, 1, 0 -> (2 + 8) + (1 + 2) = 13
        let p = dense_pattern(3);
        let mut ls = LinearSolver::new(&p, MatrixKind::General).unwrap();
        ls.factorize(&[4.0, 1.0, 0.5, 1.0, 4.0, 1.0, 0.5, 1.0, 4.0])
            .unwrap();
        assert_eq!(ls.factor_flops(), 13.0);
    }

    #[test]
    fn flops_of_dense_cholesky() {
        // dense 3x3: L column counts 3, 2, 1 -> 9 + 4 + 1
        let p = dense_pattern(3);
        let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
        assert_eq!(ls.factor_flops(), 0.0);
        let a = [4.0, 1.0, 0.5, 1.0, 4.0, 1.0, 0.5, 1.0, 4.0];
        ls.factorize(&a).unwrap();
        assert_eq!(ls.factor_flops(), 14.0);
    }
}
