//! The `f64` Cholesky factor, `LL^T` or `LDL^T`, on one symbolic analysis.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, supernodal::SupernodalLdltRef, CholeskySymbolicParams, LdltRef,
    LltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::SparseColMatRef;
use faer::{Conj, MatMut, Par, Side};

use super::csc::CscPattern;
use super::ordering::PermPair;
use super::symbolic_err;
use crate::NewtonError;

/// An `LDL^T` pivot `d_j` is rejected (fall back to LU) when `|d_j| <= LDLT_PIVOT_TOL * max|A|`.
///
/// `LDL^T` without pivoting is only stable when the pivots stay away from zero; a relative
/// threshold of `1e-8` keeps element growth below roughly `1e8`.
pub const LDLT_PIVOT_TOL: f64 = 1e-8;

/// When the symbolic analysis picks the supernodal factorization: faer's rule is supernodal when
/// its flop estimate per nonzero of `L` exceeds `40 x threshold`; its default threshold (1.0)
/// kept cloth-8 and cloth-16 simplicial, which factored 1.6x and 2.2x slower than supernodal
/// (`lbe_variants`, docs/newton.md "Simplicial or supernodal"). At 0.25 the cloths go
/// supernodal and chain-16 (a band, 2x faster simplicial) stays simplicial.
pub(super) const SUPERNODAL_THRESHOLD: SupernodalThreshold = SupernodalThreshold(0.25);

/// How an `LL^T` attempt ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum LltAttempt {
    /// A non-positive pivot: the matrix is not positive definite.
    NotPositiveDefinite,
    /// faer factored it, but the factor holds a non-finite value (overflow).
    NonFinite,
    /// A usable factor.
    Factored,
}

/// The Cholesky symbolic analysis (fill-reducing ordering, elimination structure) and the `f64`
/// values of the last `LL^T` or `LDL^T` factor on it.
pub(super) struct CholeskyFactor {
    symbolic: SymbolicCholesky<usize>,
    l_values: Vec<f64>,
    /// Sum over columns of `(nnz of column of L)^2`, fixed by the symbolic structure.
    flops: f64,
}

impl CholeskyFactor {
    /// Symbolic Cholesky of the lower triangle of `pattern` with AMD (`perm = None`) or the
    /// permutation `(perm, perm_inv)`.
    pub(super) fn new(pattern: &CscPattern, perm: Option<PermPair>) -> Result<Self, NewtonError> {
        let ordering = match &perm {
            None => SymmetricOrdering::Amd,
            Some((fwd, inv)) => {
                SymmetricOrdering::Custom(PermRef::new_checked(fwd, inv, pattern.n))
            }
        };
        let symbolic = factorize_symbolic_cholesky(
            pattern.symbolic(),
            Side::Lower,
            ordering,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SUPERNODAL_THRESHOLD,
                ..Default::default()
            },
        )
        .map_err(symbolic_err)?;
        let flops = cholesky_flops(&symbolic);
        let l_values = vec![0.0; symbolic.len_val()];
        Ok(Self {
            symbolic,
            l_values,
            flops,
        })
    }

    /// The symbolic analysis (shared by the `f32` factor of mixed precision).
    pub(super) fn symbolic(&self) -> &SymbolicCholesky<usize> {
        &self.symbolic
    }

    /// Flops of one factorization, `sum_j c_j^2` (`c_j` the entries of column `j` of `L`).
    pub(super) fn flops(&self) -> f64 {
        self.flops
    }

    /// True when faer chose its supernodal factorization for this pattern.
    pub(super) fn is_supernodal(&self) -> bool {
        matches!(self.symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_))
    }

    /// Scratch of the `f64` factorizations at `par` and of a solve with `ncols` right-hand sides.
    pub(super) fn scratch(&self, par: Par, ncols: usize) -> StackReq {
        StackReq::any_of(&[
            self.symbolic
                .factorize_numeric_llt_scratch::<f64>(par, Default::default()),
            self.symbolic
                .factorize_numeric_ldlt_scratch::<f64>(par, Default::default()),
            self.symbolic.solve_in_place_scratch::<f64>(ncols, par),
        ])
    }

    /// `LL^T` of the lower triangle of `values`.
    pub(super) fn try_llt(
        &mut self,
        pattern: &CscPattern,
        values: &[f64],
        par: Par,
        mem: &mut MemBuffer,
    ) -> LltAttempt {
        let result = self.symbolic.factorize_numeric_llt::<f64>(
            &mut self.l_values,
            SparseColMatRef::new(pattern.symbolic(), values),
            Side::Lower,
            LltRegularization::default(),
            par,
            MemStack::new(mem),
            Default::default(),
        );
        if result.is_err() {
            // Not positive definite (a non-positive pivot).
            return LltAttempt::NotPositiveDefinite;
        }
        // Positive pivots on finite input give finite factors; check anyway (overflow).
        if self.l_values.iter().all(|v| v.is_finite()) {
            LltAttempt::Factored
        } else {
            LltAttempt::NonFinite
        }
    }

    /// `LDL^T` of the lower triangle of `values` (no pivoting, no regularization); false when a
    /// pivot is at most [`LDLT_PIVOT_TOL`]` * max_abs` or the factor is not finite.
    pub(super) fn try_ldlt(
        &mut self,
        pattern: &CscPattern,
        values: &[f64],
        max_abs: f64,
        par: Par,
        mem: &mut MemBuffer,
    ) -> bool {
        let ok = self
            .symbolic
            .factorize_numeric_ldlt::<f64>(
                &mut self.l_values,
                SparseColMatRef::new(pattern.symbolic(), values),
                Side::Lower,
                LdltRegularization::default(),
                par,
                MemStack::new(mem),
                Default::default(),
            )
            .is_ok();
        if !ok || !self.l_values.iter().all(|v| v.is_finite()) {
            return false;
        }
        let tol = LDLT_PIVOT_TOL * max_abs;
        match self.symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                // Columns of L are sorted with the diagonal (holding D) first.
                let col_ptr = s.col_ptr();
                (0..pattern.n).all(|j| self.l_values[col_ptr[j]].abs() > tol)
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                let f = SupernodalLdltRef::new(s, &self.l_values);
                (0..s.n_supernodes()).all(|k| {
                    let m = f.supernode(k).val();
                    (0..m.ncols()).all(|j| m[(j, j)].abs() > tol)
                })
            }
        }
    }

    /// `x <- A^-1 x` for the `n x ncols` column-major `x` with the `LDL^T` factor (`ldlt`) or
    /// the `LL^T` one, each column with the bits of a one-column solve: a simplicial factor
    /// solves all columns in one call; a supernodal one column by column, since faer's blocked
    /// multi-column kernels change the last bits.
    pub(super) fn solve(&self, ldlt: bool, x: &mut [f64], ncols: usize, mem: &mut MemBuffer) {
        self.solve_maybe_blocked(ldlt, x, ncols, mem, false)
    }

    /// [`solve`](Self::solve), or with `blocked` every column in one call of faer's blocked
    /// kernels also on a supernodal factor: faster, with other last bits than one-column
    /// solves (still the same bits for the same input).
    pub(super) fn solve_maybe_blocked(
        &self,
        ldlt: bool,
        x: &mut [f64],
        ncols: usize,
        mem: &mut MemBuffer,
        blocked: bool,
    ) {
        let n = self.symbolic.nrows();
        if ncols > 1 && self.is_supernodal() && !blocked {
            for column in x.chunks_exact_mut(n) {
                self.solve_maybe_blocked(ldlt, column, 1, mem, false);
            }
            return;
        }
        let x = MatMut::from_column_major_slice_mut(x, n, ncols);
        let stack = MemStack::new(mem);
        if ldlt {
            LdltRef::new(&self.symbolic, &self.l_values).solve_in_place_with_conj(
                Conj::No,
                x,
                Par::Seq,
                stack,
            );
        } else {
            LltRef::new(&self.symbolic, &self.l_values).solve_in_place_with_conj(
                Conj::No,
                x,
                Par::Seq,
                stack,
            );
        }
    }
}

/// `sum_j c_j^2` over the columns of `L` of the symbolic analysis.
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
