//! Sparse direct linear solver on a fixed pattern: symbolic analysis once, numeric
//! factorization and solves many times without heap allocation.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, supernodal::SupernodalLdltRef, CholeskySymbolicParams, LdltRef,
    LltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::lu::simplicial::{
    factorize_simplicial_numeric_lu, factorize_simplicial_numeric_lu_scratch,
    solve_in_place_scratch as simplicial_lu_solve_scratch, SimplicialLu,
};
use faer::sparse::linalg::lu::supernodal::{
    factorize_supernodal_numeric_lu, factorize_supernodal_numeric_lu_scratch,
    factorize_supernodal_symbolic_lu, factorize_supernodal_symbolic_lu_scratch,
    solve_in_place_scratch as supernodal_lu_solve_scratch, SupernodalLu, SymbolicSupernodalLu,
};
use faer::sparse::linalg::{colamd, qr, LuError};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use crate::{NewtonError, SparsePattern};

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
}

struct CholeskyState {
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    /// Sum over columns of `(nnz of column of L)^2`, fixed by the symbolic structure.
    flops: f64,
}

struct LuState {
    col_perm_fwd: Vec<usize>,
    col_perm_inv: Vec<usize>,
    row_perm_fwd: Vec<usize>,
    row_perm_inv: Vec<usize>,
    numeric: LuNumeric,
}

enum LuNumeric {
    Simplicial {
        lu: SimplicialLu<usize, f64>,
        /// Scratch: entries per row of `U` (for the flop count).
        u_row_count: Vec<usize>,
    },
    Supernodal(Box<SupernodalState>),
}

struct SupernodalState {
    symbolic: SymbolicSupernodalLu<usize>,
    lu: SupernodalLu<usize, f64>,
    /// Pattern of `A^T` (CSC of the transpose) and, for each of its slots, the slot of `A` holding
    /// the same entry: faer's supernodal LU reads `A` by columns and by rows, and the transposed
    /// values are gathered in O(nnz) per factorization instead of re-transposing.
    at_col_ptr: Vec<usize>,
    at_row_idx: Vec<usize>,
    at_src: Vec<usize>,
    at_val: Vec<f64>,
    /// Fixed pseudo-random right-hand side of the probe solve and its result buffer.
    probe_rhs: Vec<f64>,
    probe: Vec<f64>,
    /// LU flops without pivoting on the structure of `A + A^T` in the column order (estimate).
    flops: f64,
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
        };
        match kind {
            MatrixKind::SymmetricPositiveDefinite => {
                if let Some((row, col)) = first_asymmetric_entry(pattern) {
                    return Err(NewtonError::PatternNotSymmetric { row, col });
                }
                this.build_cholesky()?;
            }
            MatrixKind::General => this.build_lu()?,
        }
        Ok(this)
    }

    fn symbolic_matrix(&self) -> SymbolicSparseColMatRef<'_, usize> {
        square_pattern(self.n, &self.col_ptr, &self.row_idx)
    }

    fn build_cholesky(&mut self) -> Result<(), NewtonError> {
        let symbolic = factorize_symbolic_cholesky(
            self.symbolic_matrix(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(symbolic_err)?;
        self.stats.symbolic_analyses += 1;
        let req = StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.factorize_numeric_ldlt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(1, Par::Seq),
        ]);
        let flops = cholesky_flops(&symbolic);
        let l_values = vec![0.0; symbolic.len_val()];
        self.chol = Some(CholeskyState {
            symbolic,
            l_values,
            flops,
        });
        self.grow_mem(req);
        Ok(())
    }

    /// LU symbolic analysis: COLAMD column ordering, column elimination tree and column counts of
    /// `A^T A`, faer's flop-ratio heuristic for simplicial vs supernodal, and the supernodal
    /// symbolic structure (supernode partition) when supernodal. Done once per pattern.
    fn build_lu(&mut self) -> Result<(), NewtonError> {
        let n = self.n;
        let nnz = self.row_idx.len();
        let (at_col_ptr, at_row_idx, at_src) = transpose_pattern(n, &self.col_ptr, &self.row_idx);
        let mut col_perm_fwd = vec![0usize; n];
        let mut col_perm_inv = vec![0usize; n];
        let mut etree = vec![0usize; n];
        let mut post = vec![0usize; n];
        let mut col_counts = vec![0usize; n];
        let mut min_col = vec![0usize; n];
        let mut sym_mem = MemBuffer::new(StackReq::any_of(&[
            colamd::order_scratch::<usize>(n, n, nnz),
            qr::col_etree_scratch::<usize>(n, n),
            qr::postorder_scratch::<usize>(n),
            qr::column_counts_aat_scratch::<usize>(n, n),
            factorize_supernodal_symbolic_lu_scratch::<usize>(n, n),
        ]));
        let a = square_pattern(n, &self.col_ptr, &self.row_idx);
        let at = square_pattern(n, &at_col_ptr, &at_row_idx);
        colamd::order(
            &mut col_perm_fwd,
            &mut col_perm_inv,
            a,
            colamd::Control::default(),
            MemStack::new(&mut sym_mem),
        )
        .map_err(symbolic_err)?;
        let col_perm = PermRef::new_checked(&col_perm_fwd, &col_perm_inv, n);
        let etree_ref = qr::col_etree(a, Some(col_perm), &mut etree, MemStack::new(&mut sym_mem));
        qr::postorder(&mut post, etree_ref, MemStack::new(&mut sym_mem));
        qr::column_counts_ata(
            &mut col_counts,
            &mut min_col,
            at,
            Some(col_perm),
            etree_ref,
            &post,
            MemStack::new(&mut sym_mem),
        );
        let supernodal =
            lu_flop_ratio(etree_ref.into_inner(), &col_counts, &min_col) > LU_SUPERNODAL_RATIO;
        let (numeric, req) = if supernodal {
            let symbolic = factorize_supernodal_symbolic_lu(
                a,
                Some(col_perm),
                &min_col,
                etree_ref,
                &col_counts,
                MemStack::new(&mut sym_mem),
                Default::default(),
            )
            .map_err(symbolic_err)?;
            let req = StackReq::any_of(&[
                factorize_supernodal_numeric_lu_scratch::<usize, f64>(
                    &symbolic,
                    Default::default(),
                ),
                supernodal_lu_solve_scratch::<usize, f64>(n, 1, Par::Seq),
            ]);
            let flops = lu_flops_without_pivoting(
                n,
                (&self.col_ptr, &self.row_idx),
                (&at_col_ptr, &at_row_idx),
                col_perm,
            )?;
            let mut seed = 0x9e37_79b9_7f4a_7c15u64;
            let probe_rhs = (0..n)
                .map(|_| {
                    seed = seed
                        .wrapping_mul(6_364_136_223_846_793_005)
                        .wrapping_add(1_442_695_040_888_963_407);
                    // uniform in [0.5, 1.5) with a random sign
                    let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
                    if seed & 1 == 0 {
                        0.5 + u
                    } else {
                        -0.5 - u
                    }
                })
                .collect();
            let state = SupernodalState {
                symbolic,
                lu: SupernodalLu::new(),
                at_val: vec![0.0; nnz],
                at_col_ptr,
                at_row_idx,
                at_src,
                probe_rhs,
                probe: vec![0.0; n],
                flops,
            };
            (LuNumeric::Supernodal(Box::new(state)), req)
        } else {
            let req = StackReq::any_of(&[
                factorize_simplicial_numeric_lu_scratch::<usize, f64>(n, n),
                simplicial_lu_solve_scratch::<usize, f64>(n, 1, Par::Seq),
            ]);
            let numeric = LuNumeric::Simplicial {
                lu: SimplicialLu::new(),
                u_row_count: vec![0; n],
            };
            (numeric, req)
        };
        self.stats.symbolic_analyses += 1;
        self.lu = Some(LuState {
            col_perm_fwd,
            col_perm_inv,
            row_perm_fwd: vec![0; n],
            row_perm_inv: vec![0; n],
            numeric,
        });
        self.grow_mem(req);
        Ok(())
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
        let result = self.factorize_impl(values);
        match result {
            Ok(kind) => {
                self.last = Some(kind);
                self.stats.factorizations += 1;
                if kind == FactorizationKind::Lu {
                    self.stats.lu_factorizations += 1;
                }
            }
            Err(_) => self.stats.failed_factorizations += 1,
        }
        result
    }

    fn factorize_impl(&mut self, values: &[f64]) -> Result<FactorizationKind, NewtonError> {
        if values.len() != self.row_idx.len() {
            return Err(NewtonError::DimensionMismatch {
                what: "matrix values (nnz)",
                expected: self.row_idx.len(),
                found: values.len(),
            });
        }
        let mut max_abs = 0.0f64;
        for &v in values {
            if !v.is_finite() {
                return Err(NewtonError::NonFiniteJacobian { iter: 0 });
            }
            max_abs = max_abs.max(v.abs());
        }
        if max_abs == 0.0 {
            return Err(NewtonError::SingularJacobian {
                iter: 0,
                index: 0,
                detail: "matrix is identically zero",
            });
        }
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

    fn try_llt(&mut self, values: &[f64]) -> bool {
        let a = SparseColMatRef::new(square_pattern(self.n, &self.col_ptr, &self.row_idx), values);
        let chol = self
            .chol
            .as_mut()
            .expect("SPD solver has a Cholesky symbolic");
        let stack = MemStack::new(&mut self.mem);
        let result = chol.symbolic.factorize_numeric_llt::<f64>(
            &mut chol.l_values,
            a,
            Side::Lower,
            LltRegularization::default(),
            Par::Seq,
            stack,
            Default::default(),
        );
        match result {
            Ok(_) => {
                self.stats.last_factor_flops = chol.flops;
                // Positive pivots on finite input give finite factors; check anyway (overflow).
                chol.l_values.iter().all(|v| v.is_finite())
            }
            // Not positive definite (a non-positive pivot).
            Err(_) => false,
        }
    }

    fn try_ldlt(&mut self, values: &[f64], max_abs: f64) -> bool {
        let a = SparseColMatRef::new(square_pattern(self.n, &self.col_ptr, &self.row_idx), values);
        let chol = self
            .chol
            .as_mut()
            .expect("SPD solver has a Cholesky symbolic");
        let stack = MemStack::new(&mut self.mem);
        let ok = chol
            .symbolic
            .factorize_numeric_ldlt::<f64>(
                &mut chol.l_values,
                a,
                Side::Lower,
                LdltRegularization::default(),
                Par::Seq,
                stack,
                Default::default(),
            )
            .is_ok();
        if !ok || !chol.l_values.iter().all(|v| v.is_finite()) {
            return false;
        }
        let tol = LDLT_PIVOT_TOL * max_abs;
        let pivots_ok = match chol.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                // Columns of L are sorted with the diagonal (holding D) first.
                let col_ptr = s.col_ptr();
                (0..self.n).all(|j| chol.l_values[col_ptr[j]].abs() > tol)
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                let f = SupernodalLdltRef::new(s, &chol.l_values);
                (0..s.n_supernodes()).all(|k| {
                    let m = f.supernode(k).val();
                    (0..m.ncols()).all(|j| m[(j, j)].abs() > tol)
                })
            }
        };
        if pivots_ok {
            self.stats.last_factor_flops = chol.flops;
        }
        pivots_ok
    }

    fn factorize_lu(&mut self, values: &[f64], max_abs: f64) -> Result<(), NewtonError> {
        let n = self.n;
        let a = SparseColMatRef::new(square_pattern(n, &self.col_ptr, &self.row_idx), values);
        let st = self
            .lu
            .as_mut()
            .expect("LU state built before LU factorization");
        let stack = MemStack::new(&mut self.mem);
        let col_perm = PermRef::new_checked(&st.col_perm_fwd, &st.col_perm_inv, n);
        let tol = n as f64 * LU_PIVOT_TOL_PER_DIM * max_abs;
        let flops = match &mut st.numeric {
            LuNumeric::Simplicial { lu, u_row_count } => {
                factorize_simplicial_numeric_lu(
                    &mut st.row_perm_fwd,
                    &mut st.row_perm_inv,
                    lu,
                    a,
                    col_perm,
                    stack,
                )
                .map_err(lu_err)?;
                check_simplicial_lu(lu, u_row_count, tol)?
            }
            LuNumeric::Supernodal(sn) => {
                for (dst, &src) in sn.at_val.iter_mut().zip(&sn.at_src) {
                    *dst = values[src];
                }
                let at = SparseColMatRef::new(
                    square_pattern(n, &sn.at_col_ptr, &sn.at_row_idx),
                    &sn.at_val[..],
                );
                factorize_supernodal_numeric_lu(
                    &mut st.row_perm_fwd,
                    &mut st.row_perm_inv,
                    &mut sn.lu,
                    a,
                    at,
                    col_perm,
                    &sn.symbolic,
                    Par::Seq,
                    stack,
                    Default::default(),
                )
                .map_err(lu_err)?;
                // faer keeps the supernodal factors private, so the pivot test is done on a
                // probe solve: a pivot |u_jj| <= tol makes |A^-1 b| >= |b| / tol for a generic b.
                sn.probe.copy_from_slice(&sn.probe_rhs);
                sn.lu.solve_in_place_with_conj(
                    PermRef::new_checked(&st.row_perm_fwd, &st.row_perm_inv, n),
                    col_perm,
                    Conj::No,
                    MatMut::from_column_major_slice_mut(&mut sn.probe, n, 1),
                    Par::Seq,
                    MemStack::new(&mut self.mem),
                );
                let mut x_max = 0.0f64;
                for (j, &x) in sn.probe.iter().enumerate() {
                    if !x.is_finite() {
                        return Err(NewtonError::SingularJacobian {
                            iter: 0,
                            index: j,
                            detail: "LU factors are not finite (zero pivot)",
                        });
                    }
                    x_max = x_max.max(x.abs());
                }
                let b_max = sn.probe_rhs.iter().fold(0.0f64, |m, b| m.max(b.abs()));
                if x_max * tol >= b_max * max_abs {
                    return Err(NewtonError::SingularJacobian {
                        iter: 0,
                        index: 0,
                        detail: "LU probe solve: |A^-1 b| * n*eps*max|A| >= |b| (near-zero pivot)",
                    });
                }
                sn.flops
            }
        };
        self.stats.last_factor_flops = flops;
        Ok(())
    }

    /// Solves `A x = rhs` in place with the last factorization; does not allocate.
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
        let stack = MemStack::new(&mut self.mem);
        let x = MatMut::from_column_major_slice_mut(rhs, n, 1);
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

    /// Try LL^T first again (after an indefinite matrix made the solver start at LDL^T).
    pub fn prefer_llt(&mut self) {
        self.ldlt_first = false;
    }

    /// Lifetime counters (factorizations, fallbacks, solves, symbolic analyses, last flop estimate).
    pub fn stats(&self) -> &LinearSolverStats {
        &self.stats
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
    let (cp, ri) = (p.col_ptr(), p.row_idx());
    (0..p.dim()).find_map(|j| {
        ri[cp[j]..cp[j + 1]]
            .iter()
            .find(|&&i| p.slot(j, i).is_none())
            .map(|&i| (i, j))
    })
}

fn cholesky_flops(symbolic: &SymbolicCholesky<usize>) -> f64 {
    match symbolic.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => s
            .col_ptr()
            .windows(2)
            .map(|w| ((w[1] - w[0]) as f64).powi(2))
            .sum(),
        SymbolicCholeskyRaw::Supernodal(s) => {
            let (begin, end) = (s.supernode_begin(), s.supernode_end());
            (0..s.n_supernodes())
                .map(|k| {
                    let width = end[k] - begin[k];
                    let below = s.supernode(k).pattern().len();
                    (0..width)
                        .map(|c| ((width - c + below) as f64).powi(2))
                        .sum::<f64>()
                })
                .sum()
        }
    }
}

fn lu_err(e: LuError) -> NewtonError {
    match e {
        LuError::SymbolicSingular { index } => NewtonError::SingularJacobian {
            iter: 0,
            index,
            detail: "LU found no pivot candidate (structurally singular)",
        },
        LuError::Generic(_) => NewtonError::SingularJacobian {
            iter: 0,
            index: 0,
            detail: "LU failed to allocate its factors",
        },
    }
}

/// Pivot and finiteness checks of a simplicial LU; returns its flop count
/// `sum_k (l_k + 2 l_k u_k)` with `l_k`, `u_k` the off-diagonal entries of column `k` of `L` and
/// row `k` of `U`.
fn check_simplicial_lu(
    lu: &SimplicialLu<usize, f64>,
    u_row_count: &mut [usize],
    tol: f64,
) -> Result<f64, NewtonError> {
    let l = lu.l_factor_unsorted();
    let u = lu.u_factor_unsorted();
    u_row_count.fill(0);
    // (`u.row_idx()` may be longer than the factor: faer's storage only grows.)
    for j in 0..u.ncols() {
        for &r in u.row_idx_of_col_raw(j) {
            u_row_count[r] += 1;
        }
    }
    let mut flops = 0.0;
    for (j, &u_row) in u_row_count.iter().enumerate() {
        let uj = u.val_of_col(j);
        let lj = l.val_of_col(j);
        // faer's simplicial LU stores the pivot last in each column of U (and the unit diagonal
        // first in each column of L).
        let pivot = *uj.last().unwrap_or(&0.0);
        if !pivot.is_finite() || pivot.abs() <= tol {
            return Err(NewtonError::SingularJacobian {
                iter: 0,
                index: j,
                detail: "LU pivot is zero or below n*eps*max|A|",
            });
        }
        if !uj.iter().chain(lj).all(|v| v.is_finite()) {
            return Err(NewtonError::SingularJacobian {
                iter: 0,
                index: j,
                detail: "LU factors are not finite",
            });
        }
        let lk = lj.len().saturating_sub(1) as f64;
        let uk = u_row.saturating_sub(1) as f64;
        flops += lk + 2.0 * lk * uk;
    }
    Ok(flops)
}

/// CSC pattern of the transpose and, per transposed slot, the source slot in `A` (counting sort, O(nnz)).
fn transpose_pattern(
    n: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let nnz = row_idx.len();
    let mut at_col_ptr = vec![0usize; n + 1];
    for &r in row_idx {
        at_col_ptr[r + 1] += 1;
    }
    for i in 0..n {
        at_col_ptr[i + 1] += at_col_ptr[i];
    }
    let mut next = at_col_ptr[..n].to_vec();
    let mut at_row_idx = vec![0usize; nnz];
    let mut at_src = vec![0usize; nnz];
    for j in 0..n {
        for (k, &r) in row_idx
            .iter()
            .enumerate()
            .take(col_ptr[j + 1])
            .skip(col_ptr[j])
        {
            at_row_idx[next[r]] = j;
            at_src[next[r]] = k;
            next[r] += 1;
        }
    }
    (at_col_ptr, at_row_idx, at_src)
}

/// faer's simplicial-vs-supernodal LU criterion (as in `lu::factorize_symbolic_lu`): with `r_j`
/// the column counts of the Cholesky factor of `A^T A` and `h_j` those of the Householder
/// vectors, `sum (h_j + h_j r_j) / sum (h_j + r_j)`.
fn lu_flop_ratio(etree: &[isize], col_counts: &[usize], min_col: &[usize]) -> f64 {
    let n = col_counts.len();
    let mut h = vec![0usize; n];
    for &c in min_col {
        if c < n {
            h[c] += 1;
        }
    }
    for j in 0..n {
        if let Ok(parent) = usize::try_from(etree[j]) {
            h[parent] += h[j].saturating_sub(1);
        }
    }
    let (mut flops, mut nnz) = (0.0f64, 0.0f64);
    for (&hj, &rj) in h.iter().zip(col_counts) {
        let (hj, rj) = (hj as f64, rj as f64);
        flops += hj + hj * rj;
        nnz += hj + rj;
    }
    flops / nnz.max(1.0)
}

/// Flops of LU without pivoting (`P = Q`) on the structure of `A + A^T` in the column order `q`:
/// `sum_k (c_k + 2 c_k^2)` with `c_k` the below-diagonal count of column `k` of its Cholesky
/// factor. Exact for a structurally symmetric matrix factored without row interchanges.
fn lu_flops_without_pivoting(
    n: usize,
    a: (&[usize], &[usize]),
    at: (&[usize], &[usize]),
    q: PermRef<'_, usize>,
) -> Result<f64, NewtonError> {
    // Lower triangle of A + A^T: merge the rows >= j of column j of A and of A^T.
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::with_capacity(a.1.len());
    col_ptr.push(0);
    for j in 0..n {
        let lower = |cp: &[usize], ri: &'_ [usize]| {
            let col = &ri[cp[j]..cp[j + 1]];
            let start = col.partition_point(|&i| i < j);
            col[start..].to_vec()
        };
        let (x, y) = (lower(a.0, a.1), lower(at.0, at.1));
        let (mut p, mut r) = (0, 0);
        while p < x.len() || r < y.len() {
            let next = match (x.get(p), y.get(r)) {
                (Some(&u), Some(&v)) if u == v => {
                    p += 1;
                    r += 1;
                    u
                }
                (Some(&u), Some(&v)) if u < v => {
                    p += 1;
                    u
                }
                (Some(&u), None) => {
                    p += 1;
                    u
                }
                (_, Some(&v)) => {
                    r += 1;
                    v
                }
                (None, None) => unreachable!(),
            };
            row_idx.push(next);
        }
        col_ptr.push(row_idx.len());
    }
    let sym = factorize_symbolic_cholesky(
        square_pattern(n, &col_ptr, &row_idx),
        Side::Lower,
        SymmetricOrdering::Custom(q),
        CholeskySymbolicParams {
            supernodal_flop_ratio_threshold:
                faer::sparse::linalg::SupernodalThreshold::FORCE_SIMPLICIAL,
            ..Default::default()
        },
    )
    .map_err(symbolic_err)?;
    Ok(match sym.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => s
            .col_ptr()
            .windows(2)
            .map(|w| {
                let c = (w[1] - w[0]).saturating_sub(1) as f64;
                c + 2.0 * c * c
            })
            .sum(),
        SymbolicCholeskyRaw::Supernodal(_) => unreachable!("simplicial forced"),
    })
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
    fn lu_flop_estimate_matches_simplicial_count_without_pivoting() {
        // Symmetric, diagonally dominant by columns: partial pivoting keeps the diagonal, so the
        // simplicial LU has exactly the structure of the Cholesky factor of A + A^T in COLAMD order.
        let m = 9;
        let mut e = Vec::new();
        for y in 0..m {
            for x in 0..m {
                let i = x + m * y;
                e.push((i, i));
                for (ok, j) in [(x + 1 < m, i + 1), (y + 1 < m, i + m), (x + 2 < m, i + 2)] {
                    if ok {
                        e.push((i, j));
                        e.push((j, i));
                    }
                }
            }
        }
        let p = SparsePattern::from_entries(m * m, &e).unwrap();
        let v: Vec<f64> = (0..m * m)
            .flat_map(|j| (p.col_ptr()[j]..p.col_ptr()[j + 1]).map(move |s| (j, s)))
            .map(|(j, s)| if p.row_idx()[s] == j { 10.0 } else { -1.0 })
            .collect();
        let mut ls = LinearSolver::new(&p, MatrixKind::General).unwrap();
        assert_eq!(ls.lu_is_supernodal(), Some(false));
        ls.factorize(&v).unwrap();
        let st = ls.lu.as_ref().unwrap();
        assert!(st
            .row_perm_fwd
            .iter()
            .zip(&st.col_perm_fwd)
            .all(|(r, c)| r == c));
        let (at_cp, at_ri, _) = transpose_pattern(ls.n, &ls.col_ptr, &ls.row_idx);
        let estimate = lu_flops_without_pivoting(
            ls.n,
            (&ls.col_ptr, &ls.row_idx),
            (&at_cp, &at_ri),
            PermRef::new_checked(&st.col_perm_fwd, &st.col_perm_inv, ls.n),
        )
        .unwrap();
        assert_eq!(ls.factor_flops(), estimate);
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
