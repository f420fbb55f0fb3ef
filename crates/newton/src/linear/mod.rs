//! Sparse direct linear solver on a fixed pattern: symbolic analysis once, numeric
//! factorization and solves many times without heap allocation.

mod cholesky;
mod lu;
mod ordering;
mod refinement;

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{LdltRef, LltRef, SymbolicCholeskyRaw};
use faer::sparse::SymbolicSparseColMatRef;
use faer::{Conj, MatMut, Par};

use crate::{NewtonError, SparsePattern};
use cholesky::CholeskyState;
use lu::{LuNumeric, LuState};
pub use ordering::{nested_dissection, Ordering, ND_LEAF};
use refinement::{IterWork, MixedState};
pub use refinement::{
    MAX_REFINEMENT_STEPS, MIXED_BACKWARD_ERROR_TARGET, MIXED_BACKWARD_ERROR_TOL,
    REFINEMENT_CONTRACTION,
};

/// An `LDL^T` pivot `d_j` is rejected (fall back to LU) when `|d_j| <= LDLT_PIVOT_TOL * max|A|`.
///
/// `LDL^T` without pivoting is only stable when the pivots stay away from zero; a relative
/// threshold of `1e-8` keeps element growth below roughly `1e8`.
pub const LDLT_PIVOT_TOL: f64 = 1e-8;

/// An LU pivot `u_jj` is reported singular when `|u_jj| <= n * f64::EPSILON * max|A|`.
///
/// For the supernodal LU (whose factors faer does not expose) the same threshold is applied to a
/// probe solve: the factorization is rejected when `max|A| * |x|_inf * n * eps >= |b|_inf` for
/// `x = A^-1 b` and a fixed pseudo-random `b` (see [`LinearSolver`]).
pub const LU_PIVOT_TOL_PER_DIM: f64 = f64::EPSILON;

/// faer's heuristic for choosing the supernodal LU: the ratio of the (George-Ng upper bound)
/// factorization flops to the factor entries, `flops / nnz > LU_SUPERNODAL_RATIO` (faer's
/// `SupernodalThreshold::AUTO` times its internal factor 40, replicated here).
const LU_SUPERNODAL_RATIO: f64 = 40.0;

/// Which factorization a matrix gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MatrixKind {
    /// Symmetric (full pattern and full values stored): try Cholesky `LL^T`, fall back to `LDL^T`, then LU.
    SymmetricPositiveDefinite,
    /// General square matrix: sparse LU with partial pivoting.
    General,
}

/// Which factorization was actually used for the last `factorize()`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FactorizationKind {
    /// Cholesky `A = L L^T` (fill-reducing AMD ordering).
    Llt,
    /// `A = L D L^T` without pivoting or regularization, on the Cholesky symbolic structure.
    Ldlt,
    /// `P A Q = L U` with COLAMD column ordering and partial (row) pivoting.
    Lu,
}

/// Precision of the numeric factorization ([`LinearSolver::set_precision`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum FactorPrecision {
    /// `f64` factorization and a direct solve (the default).
    #[default]
    Double,
    /// `f32` Cholesky factor plus `f64` iterative refinement against the `f64` matrix until the
    /// componentwise backward error is that of an `f64` solve ([`MIXED_BACKWARD_ERROR_TARGET`],
    /// or [`MIXED_BACKWARD_ERROR_TOL`] where refinement stops contracting); an `f64` factorization (counted in
    /// [`LinearSolverStats::f64_fallbacks`]) when the `f32` `LL^T` fails or refinement stalls.
    /// Only for [`MatrixKind::SymmetricPositiveDefinite`]; a general solver ignores it.
    Mixed,
    /// `Mixed` when the symbolic Cholesky's flop count is at least [`MIXED_MIN_FLOPS`],
    /// `Double` below (where the refinement steps cost more than the `f32` factorization
    /// saves); resolved by [`LinearSolver::set_precision`], which [`LinearSolver::precision`]
    /// then reports.
    Auto,
}

/// Smallest Cholesky flop count at which [`FactorPrecision::Auto`] takes mixed precision.
/// Measured per linearized-backward-Euler step (docs/benchmarks.md, "Mixed precision at equal
/// accuracy"): mixed / `f64` was 1.04-1.14 on cloth-16 (3.8e6 flops), about 1 on cloth-32
/// (5.0e7) and 0.95 on cloth-64 (4.3e8); the threshold sits between cloth-32 and cloth-64.
pub const MIXED_MIN_FLOPS: f64 = 1e8;

/// Counters kept by a [`LinearSolver`] over its lifetime.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LinearSolverStats {
    /// Symbolic analyses performed (Cholesky at set-up for SPD, LU at set-up for General or at the first fallback).
    pub symbolic_analyses: usize,
    /// Successful numeric factorizations (`factorize` calls returning `Ok`).
    pub factorizations: usize,
    /// `factorize` calls that returned an error.
    pub failed_factorizations: usize,
    /// Cholesky `LL^T` attempts that failed (matrix not positive definite) and fell back.
    pub llt_failures: usize,
    /// `LDL^T` attempts that failed (zero or tiny pivot) and fell back to LU.
    pub ldlt_failures: usize,
    /// Successful factorizations that ended in LU (General kind or SPD fallback).
    pub lu_factorizations: usize,
    /// Successful `solve_in_place` calls.
    pub solves: usize,
    /// Flop estimate of the last successful numeric factorization (see [`LinearSolver::factor_flops`]).
    pub last_factor_flops: f64,
    /// Successful `f32` factorizations (mixed precision).
    pub mixed_factorizations: usize,
    /// Iterations beyond direct solves: refinement corrections after the first `f32` solve of a
    /// mixed solve, plus every factor application of [`LinearSolver::solve_preconditioned`].
    pub linear_iterations: usize,
    /// Mixed-precision factorizations or solves that fell back to an `f64` factorization
    /// (`f32` `LL^T` failed, or refinement stalled).
    pub f64_fallbacks: usize,
}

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
/// Because faer does not expose the supernodal LU factors, the pivot test `|u_jj| <= n eps max|A|`
/// of the simplicial LU is replaced there by a probe solve with a fixed pseudo-random `b`
/// (`|b_i|` in `[0.5, 1.5)`): the factorization is rejected as singular when `x = A^-1 b` is not
/// finite or `max|A| * |x|_inf * n * eps >= |b|_inf` (a small pivot `d` gives `|x| ~ |b| / d`).
/// It costs one extra solve per factorization (about 5% of the factorization at cloth-64).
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
    n: usize,
    kind: MatrixKind,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    chol: Option<CholeskyState>,
    lu: Option<LuState>,
    mem_req: StackReq,
    mem: MemBuffer,
    last: Option<FactorizationKind>,
    /// Set after the first failed LL^T: later SPD factorizations start at LDL^T.
    ldlt_first: bool,
    stats: LinearSolverStats,
    precision: FactorPrecision,
    /// Buffers of the mixed-precision path (`set_precision(Mixed)` on an SPD solver).
    mixed: Option<MixedState>,
    /// True when the last `factorize` produced the `f32` factor (solves refine).
    mixed_active: bool,
    work: IterWork,
    /// Parallelism of faer's dense kernels.
    par: Par,
    /// Right-hand sides the scratch memory holds room for ([`LinearSolver::reserve_columns`]).
    rhs_columns: usize,
}

impl core::fmt::Debug for LinearSolver {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("LinearSolver")
            .field("n", &self.n)
            .field("nnz", &self.row_idx.len())
            .field("kind", &self.kind)
            .field("last", &self.last)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

/// The `n x n` CSC pattern over borrowed column pointers and row indices (a free function,
/// so the borrow stays on those fields while the factor buffers are borrowed mutably).
fn square_pattern<'a>(
    n: usize,
    col_ptr: &'a [usize],
    row_idx: &'a [usize],
) -> SymbolicSparseColMatRef<'a, usize> {
    SymbolicSparseColMatRef::new_checked(n, n, col_ptr, None, row_idx)
}

fn symbolic_err(_: faer::sparse::FaerError) -> NewtonError {
    NewtonError::SymbolicAnalysis {
        detail: "faer symbolic analysis failed (out of memory or index overflow)",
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
            n,
            kind,
            col_ptr: pattern.col_ptr().to_vec(),
            row_idx: pattern.row_idx().to_vec(),
            chol: None,
            lu: None,
            mem_req: StackReq::EMPTY,
            mem: MemBuffer::new(StackReq::EMPTY),
            last: None,
            ldlt_first: false,
            stats: LinearSolverStats::default(),
            precision: FactorPrecision::Double,
            mixed: None,
            mixed_active: false,
            work: IterWork::new(n),
            par: Par::Seq,
            rhs_columns: 1,
        };
        match kind {
            MatrixKind::SymmetricPositiveDefinite => {
                if let Some((row, col)) = first_asymmetric_entry(pattern) {
                    return Err(NewtonError::PatternNotSymmetric { row, col });
                }
                let perm = ordering::permutation(ordering, n, &this.col_ptr, &this.row_idx)?;
                this.build_cholesky(perm)?;
            }
            MatrixKind::General => this.build_lu()?,
        }
        Ok(this)
    }

    fn symbolic_matrix(&self) -> SymbolicSparseColMatRef<'_, usize> {
        square_pattern(self.n, &self.col_ptr, &self.row_idx)
    }

    fn grow_mem(&mut self, req: StackReq) {
        let new_req = self.mem_req.or(req);
        if new_req.size_bytes() > self.mem_req.size_bytes()
            || new_req.align_bytes() > self.mem_req.align_bytes()
        {
            self.mem = MemBuffer::new(new_req);
        }
        self.mem_req = new_req;
    }

    /// Matrix dimension.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Number of pattern entries (required length of the `values` slice).
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Which kind of matrix this solver was built for.
    pub fn matrix_kind(&self) -> MatrixKind {
        self.kind
    }

    /// `Some(true)` if faer chose its supernodal Cholesky for this pattern, `Some(false)` for simplicial, `None` for General.
    pub fn cholesky_is_supernodal(&self) -> Option<bool> {
        self.chol
            .as_ref()
            .map(|c| matches!(c.symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_)))
    }

    /// `Some(true)` if the LU symbolic analysis chose faer's supernodal LU, `Some(false)` for
    /// simplicial, `None` while no LU analysis exists (an SPD solver that never fell back to LU).
    pub fn lu_is_supernodal(&self) -> Option<bool> {
        self.lu
            .as_ref()
            .map(|st| matches!(st.numeric, LuNumeric::Supernodal(_)))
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
            FactorPrecision::Auto => match &self.chol {
                Some(c) if c.flops >= MIXED_MIN_FLOPS => FactorPrecision::Mixed,
                _ => FactorPrecision::Double,
            },
            p => p,
        };
        self.precision = precision;
        if precision == FactorPrecision::Mixed && self.mixed.is_none() {
            if let Some(c) = &self.chol {
                let permuted = match (c.symbolic.raw(), c.symbolic.perm()) {
                    (SymbolicCholeskyRaw::Supernodal(_), Some(perm)) => {
                        Some(cholesky::PermutedLower::new(
                            self.n,
                            &self.col_ptr,
                            &self.row_idx,
                            perm.arrays().1,
                        ))
                    }
                    _ => None,
                };
                let state = MixedState::new(self.nnz(), c.symbolic.len_val(), self.n, permuted);
                let req = cholesky::cholesky_scratch(&c.symbolic, self.par, true);
                self.mixed = Some(state);
                self.grow_mem(req);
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
        if let Some(c) = &self.chol {
            let req = cholesky::cholesky_scratch(&c.symbolic, self.par, self.mixed.is_some());
            self.grow_mem(req);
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

    /// Checks lengths and finiteness; returns `max|a_ij|` over the entries the factorization
    /// reads (the lower triangle for SPD).
    fn check_values(&self, values: &[f64]) -> Result<f64, NewtonError> {
        if values.len() != self.row_idx.len() {
            return Err(NewtonError::DimensionMismatch {
                what: "matrix values (nnz)",
                expected: self.row_idx.len(),
                found: values.len(),
            });
        }
        let mut max_abs = 0.0f64;
        let lower_only = self.kind == MatrixKind::SymmetricPositiveDefinite;
        for j in 0..self.n {
            let range = self.col_ptr[j]..self.col_ptr[j + 1];
            for (&i, &v) in self.row_idx[range.clone()].iter().zip(&values[range]) {
                if lower_only && i < j {
                    continue;
                }
                if !v.is_finite() {
                    return Err(NewtonError::NonFiniteJacobian { iter: 0 });
                }
                max_abs = max_abs.max(v.abs());
            }
        }
        if max_abs == 0.0 {
            return Err(NewtonError::SingularJacobian {
                iter: 0,
                index: 0,
                detail: "matrix is identically zero",
            });
        }
        Ok(max_abs)
    }

    /// `f32` `LL^T` of an SPD matrix, or the `f64` chain when it fails (counted).
    fn factorize_mixed(&mut self, values: &[f64]) -> Result<FactorizationKind, NewtonError> {
        self.check_values(values)?;
        if !self.ldlt_first {
            self.store_mixed_matrix(values);
            if self.try_llt_f32() {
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
        let max_abs = self.check_values(values)?;
        if self.kind == MatrixKind::SymmetricPositiveDefinite {
            if !self.ldlt_first {
                if self.try_llt(values) {
                    return Ok(FactorizationKind::Llt);
                }
                self.stats.llt_failures += 1;
                // Indefinite once (compressed springs): start at LDL^T from now on rather
                // than paying for a failed LL^T on every call.
                self.ldlt_first = true;
            }
            if self.try_ldlt(values, max_abs) {
                return Ok(FactorizationKind::Ldlt);
            }
            self.stats.ldlt_failures += 1;
            if self.lu.is_none() {
                self.build_lu()?;
            }
        }
        self.factorize_lu(values, max_abs)?;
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
        let n = self.n;
        if rhs.len() != n {
            return Err(NewtonError::DimensionMismatch {
                what: "right-hand side",
                expected: n,
                found: rhs.len(),
            });
        }
        let kind = self.last.ok_or(NewtonError::NotFactorized)?;
        if self.mixed_active {
            self.solve_mixed(rhs)?;
        } else {
            self.solve_direct(kind, rhs);
        }
        if let Some(index) = rhs.iter().position(|v| !v.is_finite()) {
            return Err(NewtonError::SingularJacobian {
                iter: 0,
                index,
                detail: "linear solve produced a non-finite value",
            });
        }
        self.stats.solves += 1;
        Ok(())
    }

    /// Grows the scratch memory, once, so that [`solve_columns_in_place`](Self::solve_columns_in_place)
    /// with up to `ncols` right-hand sides does not allocate (call it at set-up).
    pub fn reserve_columns(&mut self, ncols: usize) {
        if ncols <= self.rhs_columns {
            return;
        }
        self.rhs_columns = ncols;
        if let Some(c) = &self.chol {
            let req = c.symbolic.solve_in_place_scratch::<f64>(ncols, Par::Seq);
            self.grow_mem(req);
        }
        if let Some(st) = &self.lu {
            let req = lu::lu_solve_scratch(&st.numeric, self.n, ncols);
            self.grow_mem(req);
        }
    }

    /// Solves `A X = rhs` in place for `ncols` right-hand sides at once (`rhs` column-major,
    /// `n x ncols`) with the factorization of the last [`factorize`](Self::factorize): each
    /// column gets the bits [`solve_in_place`](Self::solve_in_place) would give it, and each
    /// counts as one solve in [`LinearSolverStats::solves`]. Simplicial `f64` factors solve all
    /// columns in one pass; supernodal ones column by column (faer's blocked multi-column solve
    /// changes the last bits), and an `f32` factor (mixed precision) refines column by column. Does not
    /// allocate after [`reserve_columns(ncols)`](Self::reserve_columns) (without it, the first
    /// call grows the scratch memory).
    ///
    /// Errors: as `solve_in_place`, with [`NewtonError::DimensionMismatch`] when
    /// `rhs.len() != n * ncols`.
    pub fn solve_columns_in_place(
        &mut self,
        rhs: &mut [f64],
        ncols: usize,
    ) -> Result<(), NewtonError> {
        let n = self.n;
        if Some(rhs.len()) != n.checked_mul(ncols) {
            return Err(NewtonError::DimensionMismatch {
                what: "right-hand sides (n x ncols)",
                expected: n.saturating_mul(ncols),
                found: rhs.len(),
            });
        }
        let kind = self.last.ok_or(NewtonError::NotFactorized)?;
        if ncols == 0 {
            return Ok(());
        }
        self.reserve_columns(ncols);
        if self.mixed_active {
            for column in rhs.chunks_exact_mut(n) {
                if self.mixed_active {
                    self.solve_mixed(column)?;
                } else {
                    let kind = self.last.ok_or(NewtonError::NotFactorized)?;
                    self.solve_direct(kind, column);
                }
            }
        } else if self.columns_solve_together(kind) {
            self.solve_direct_columns(kind, rhs, ncols);
        } else {
            for column in rhs.chunks_exact_mut(n) {
                self.solve_direct(kind, column);
            }
        }
        if let Some(index) = rhs.iter().position(|v| !v.is_finite()) {
            return Err(NewtonError::SingularJacobian {
                iter: 0,
                index: index % n,
                detail: "linear solve produced a non-finite value",
            });
        }
        self.stats.solves += ncols;
        Ok(())
    }

    /// True when faer's multi-column solve with the factor `kind` gives every column the bits of
    /// a one-column solve: the simplicial factors. The supernodal ones differ in the last bits
    /// (faer's dense kernels block several columns differently), so their columns go one by one.
    fn columns_solve_together(&self, kind: FactorizationKind) -> bool {
        match kind {
            FactorizationKind::Llt | FactorizationKind::Ldlt => {
                self.cholesky_is_supernodal() == Some(false)
            }
            FactorizationKind::Lu => self.lu_is_supernodal() == Some(false),
        }
    }

    /// `rhs <- A^-1 rhs` with the `f64` factorization `kind` (no checks, no counting).
    fn solve_direct(&mut self, kind: FactorizationKind, rhs: &mut [f64]) {
        self.solve_direct_columns(kind, rhs, 1);
    }

    /// `rhs <- A^-1 rhs` for the `ncols` columns of the column-major `n x ncols` `rhs`, all
    /// at once, with the `f64` factorization `kind` (no checks, no counting).
    fn solve_direct_columns(&mut self, kind: FactorizationKind, rhs: &mut [f64], ncols: usize) {
        let n = self.n;
        let stack = MemStack::new(&mut self.mem);
        let x = MatMut::from_column_major_slice_mut(rhs, n, ncols);
        match kind {
            FactorizationKind::Llt => {
                let c = self.chol.as_ref().expect("Cholesky state");
                LltRef::new(&c.symbolic, &c.l_values).solve_in_place_with_conj(
                    Conj::No,
                    x,
                    Par::Seq,
                    stack,
                );
            }
            FactorizationKind::Ldlt => {
                let c = self.chol.as_ref().expect("Cholesky state");
                LdltRef::new(&c.symbolic, &c.l_values).solve_in_place_with_conj(
                    Conj::No,
                    x,
                    Par::Seq,
                    stack,
                );
            }
            FactorizationKind::Lu => {
                let st = self.lu.as_ref().expect("LU state");
                let row_perm = PermRef::new_checked(&st.row_perm_fwd, &st.row_perm_inv, n);
                let col_perm = PermRef::new_checked(&st.col_perm_fwd, &st.col_perm_inv, n);
                match &st.numeric {
                    LuNumeric::Simplicial { lu, .. } => lu.solve_in_place_with_conj(
                        row_perm,
                        col_perm,
                        Conj::No,
                        x,
                        Par::Seq,
                        stack,
                    ),
                    LuNumeric::Supernodal(sn) => sn.lu.solve_in_place_with_conj(
                        row_perm,
                        col_perm,
                        Conj::No,
                        x,
                        Par::Seq,
                        stack,
                    ),
                }
            }
        }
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
        self.chol.as_ref().map(|c| c.flops)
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

/// First `(row, col)` whose transpose `(col, row)` is missing from the pattern.
fn first_asymmetric_entry(p: &SparsePattern) -> Option<(usize, usize)> {
    p.first_asymmetric_entry()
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

    #[test]
    fn fused_f32_gather_gives_the_bits_of_faers_permuting_factorization() {
        // A 2D grid Laplacian plus identity, 3 dofs per node, under AMD: supernodal.
        let m = 12;
        let mut entries = Vec::new();
        for y in 0..m {
            for x in 0..m {
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let (x2, y2) = (x + dx, y + dy);
                    if x2 < m && y2 < m {
                        for a in 0..3 {
                            for b in 0..3 {
                                let (i, j) = (3 * (x + m * y) + a, 3 * (x2 + m * y2) + b);
                                entries.extend([(i, j), (j, i)]);
                            }
                        }
                    }
                }
            }
        }
        let p = SparsePattern::from_entries(3 * m * m, &entries).unwrap();
        let values: Vec<f64> = (0..p.dim())
            .flat_map(|j| (p.col_ptr()[j]..p.col_ptr()[j + 1]).map(move |s| (j, s)))
            .map(|(j, s)| {
                let i = p.row_idx()[s];
                if i == j {
                    40.0
                } else {
                    -1.0 / (1.0 + ((i * 7 + j * 3) % 5) as f64)
                }
            })
            .collect();
        let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
        assert_eq!(ls.cholesky_is_supernodal(), Some(true));
        ls.set_precision(FactorPrecision::Mixed);
        assert!(ls.mixed.as_ref().unwrap().permuted.is_some());
        ls.factorize(&values).unwrap();
        assert!(ls.factor_is_f32());
        // faer's own path: f32 values in slot order, permuted inside factorize_numeric_llt.
        let a32: Vec<f32> = values.iter().map(|&v| v as f32).collect();
        let c = ls.chol.as_ref().unwrap();
        let mut l32 = vec![0.0f32; c.symbolic.len_val()];
        let mut mem = MemBuffer::new(cholesky::cholesky_scratch(&c.symbolic, Par::Seq, true));
        c.symbolic
            .factorize_numeric_llt::<f32>(
                &mut l32,
                faer::sparse::SparseColMatRef::new(ls.symbolic_matrix(), &a32[..]),
                faer::Side::Lower,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .unwrap();
        let fused = &ls.mixed.as_ref().unwrap().l32;
        assert!(fused
            .iter()
            .zip(&l32)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
    }
}
