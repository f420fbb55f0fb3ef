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
use faer::sparse::linalg::colamd;
use faer::sparse::linalg::lu::simplicial::{
    factorize_simplicial_numeric_lu, factorize_simplicial_numeric_lu_scratch,
    solve_in_place_scratch as lu_solve_in_place_scratch, SimplicialLu,
};
use faer::sparse::linalg::LuError;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use crate::{NewtonError, SparsePattern};

/// An `LDL^T` pivot `d_j` is rejected (fall back to LU) when `|d_j| <= LDLT_PIVOT_TOL * max|A|`.
///
/// `LDL^T` without pivoting is only stable when the pivots stay away from zero; a relative
/// threshold of `1e-8` keeps element growth below roughly `1e8`.
pub const LDLT_PIVOT_TOL: f64 = 1e-8;

/// An LU pivot `u_jj` is reported singular when `|u_jj| <= n * f64::EPSILON * max|A|`.
pub const LU_PIVOT_TOL_PER_DIM: f64 = f64::EPSILON;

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
    lu: SimplicialLu<usize, f64>,
}

/// Sparse direct linear solver with reused symbolic analysis and allocation-free factorize/solve.
///
/// * `SymmetricPositiveDefinite`: Cholesky symbolic analysis (AMD ordering) at construction;
///   `factorize` tries `LL^T`, then `LDL^T` (same symbolic structure, no regularization), then
///   LU. Only the **lower triangle** (`row >= col`) of the values is read by `LL^T`/`LDL^T`; the
///   LU fallback reads the full matrix, so the pattern must hold the full symmetric pattern.
/// * `General`: COLAMD ordering at construction, simplicial LU with partial pivoting.
///
/// The LU structures of an SPD solver are built lazily the first time a fallback reaches LU and
/// are kept afterwards. All scratch memory lives in one `MemBuffer` sized at set-up (and grown
/// once when the lazy LU is built), so after the first factorization of each kind `factorize`
/// and `solve_in_place` do not touch the heap. Exception: faer's simplicial LU grows its L/U
/// storage when a new pivot sequence creates more fill than any earlier factorization; the storage
/// never shrinks, so this stops after the high-water mark is reached.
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
        SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.col_ptr, None, &self.row_idx)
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

    fn build_lu(&mut self) -> Result<(), NewtonError> {
        let n = self.n;
        let nnz = self.row_idx.len();
        let mut col_perm_fwd = vec![0usize; n];
        let mut col_perm_inv = vec![0usize; n];
        {
            let mut order_mem = MemBuffer::new(colamd::order_scratch::<usize>(n, n, nnz));
            colamd::order(
                &mut col_perm_fwd,
                &mut col_perm_inv,
                self.symbolic_matrix(),
                colamd::Control::default(),
                MemStack::new(&mut order_mem),
            )
            .map_err(symbolic_err)?;
        }
        self.stats.symbolic_analyses += 1;
        let req = StackReq::any_of(&[
            factorize_simplicial_numeric_lu_scratch::<usize, f64>(n, n),
            lu_solve_in_place_scratch::<usize, f64>(n, 1, Par::Seq),
        ]);
        self.lu = Some(LuState {
            col_perm_fwd,
            col_perm_inv,
            row_perm_fwd: vec![0; n],
            row_perm_inv: vec![0; n],
            lu: SimplicialLu::new(),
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
            if self.try_llt(values) {
                return Ok(FactorizationKind::Llt);
            }
            self.stats.llt_failures += 1;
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
        let a = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(
                self.n,
                self.n,
                &self.col_ptr,
                None,
                &self.row_idx,
            ),
            values,
        );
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
        let a = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(
                self.n,
                self.n,
                &self.col_ptr,
                None,
                &self.row_idx,
            ),
            values,
        );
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
        let a = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx),
            values,
        );
        let st = self
            .lu
            .as_mut()
            .expect("LU state built before LU factorization");
        let stack = MemStack::new(&mut self.mem);
        let col_perm = PermRef::new_checked(&st.col_perm_fwd, &st.col_perm_inv, n);
        factorize_simplicial_numeric_lu(
            &mut st.row_perm_fwd,
            &mut st.row_perm_inv,
            &mut st.lu,
            a,
            col_perm,
            stack,
        )
        .map_err(|e| match e {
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
        })?;
        let tol = n as f64 * LU_PIVOT_TOL_PER_DIM * max_abs;
        let l = st.lu.l_factor_unsorted();
        let u = st.lu.u_factor_unsorted();
        let mut flops = 0.0;
        for j in 0..n {
            let uj = u.val_of_col(j);
            let lj = l.val_of_col(j);
            // faer's simplicial LU stores the pivot last in each column of U.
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
            flops += (lj.len() * uj.len()) as f64;
        }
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
                st.lu.solve_in_place_with_conj(
                    PermRef::new_checked(&st.row_perm_fwd, &st.row_perm_inv, n),
                    PermRef::new_checked(&st.col_perm_fwd, &st.col_perm_inv, n),
                    Conj::No,
                    x,
                    Par::Seq,
                    stack,
                );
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

    /// Lifetime counters (factorizations, fallbacks, solves, symbolic analyses, last flop estimate).
    pub fn stats(&self) -> &LinearSolverStats {
        &self.stats
    }

    /// Flop estimate of the last successful numeric factorization, for a GFLOP/s figure.
    ///
    /// * `LL^T` / `LDL^T`: `sum_j c_j^2` where `c_j` is the number of stored entries in column `j`
    ///   of `L` (diagonal included); fixed by the symbolic analysis.
    /// * LU: `sum_j nnz(L[:, j]) * nnz(U[:, j])`, from the factors actually produced.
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
