//! Cholesky LL^T and LDL^T (f64, and f32 for mixed precision) on one symbolic analysis.

use faer::dyn_stack::{MemStack, StackReq};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, supernodal, supernodal::SupernodalLdltRef, CholeskySymbolicParams,
    SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::SparseColMatRef;
use faer::{Par, Side};

use super::{square_pattern, symbolic_err, LinearSolver, LDLT_PIVOT_TOL};
use crate::NewtonError;

/// When the symbolic analysis picks the supernodal factorization: faer's rule is supernodal when
/// its flop estimate per nonzero of `L` exceeds `40 x threshold`; its default threshold (1.0)
/// kept cloth-8 and cloth-16 simplicial, which factored 1.6x and 2.2x slower than supernodal
/// (`lbe_variants`, docs/newton.md "Simplicial or supernodal"). At 0.25 the cloths go
/// supernodal and chain-16 (a band, 2x faster simplicial) stays simplicial.
pub(super) const SUPERNODAL_THRESHOLD: SupernodalThreshold = SupernodalThreshold(0.25);

/// The lower triangle of `P A P^T` (`P` the symbolic analysis's ordering) as a compressed-column
/// pattern, with the slot of `A` each entry comes from: one gather per factorization
/// (`a_perm[k] = values[source[k]] as f32`) replaces the `f64` to `f32` copy of the values and
/// faer's `permute_self_adjoint_to_unsorted` (a counting sort per call) of the mixed-precision
/// supernodal factorization, which then calls faer's low-level supernodal `LL^T` directly.
pub(super) struct PermutedLower {
    pub(super) col_ptr: Vec<usize>,
    pub(super) row_idx: Vec<usize>,
    /// `source[k]`: the slot of `A` (lower triangle, `row >= col`) entry `k` holds.
    pub(super) source: Vec<usize>,
}

impl PermutedLower {
    /// Built at set-up from `A`'s pattern and `perm_inv` (old index -> new index); rows sorted
    /// within each column.
    pub(super) fn new(n: usize, col_ptr: &[usize], row_idx: &[usize], perm_inv: &[usize]) -> Self {
        // (new column, new row, source slot) of every lower-triangle entry of A.
        let entries = (0..n).flat_map(|j| {
            (col_ptr[j]..col_ptr[j + 1])
                .filter(move |&s| row_idx[s] >= j)
                .map(move |s| {
                    let (pi, pj) = (perm_inv[row_idx[s]], perm_inv[j]);
                    (pi.min(pj), pi.max(pj), s)
                })
        });
        let mut new_col_ptr = vec![0usize; n + 1];
        for (c, _, _) in entries.clone() {
            new_col_ptr[c + 1] += 1;
        }
        for j in 0..n {
            new_col_ptr[j + 1] += new_col_ptr[j];
        }
        let nnz = new_col_ptr[n];
        let mut next = new_col_ptr.clone();
        let mut pairs = vec![(0usize, 0usize); nnz];
        for (c, r, s) in entries {
            pairs[next[c]] = (r, s);
            next[c] += 1;
        }
        for j in 0..n {
            pairs[new_col_ptr[j]..new_col_ptr[j + 1]].sort_unstable();
        }
        Self {
            col_ptr: new_col_ptr,
            row_idx: pairs.iter().map(|p| p.0).collect(),
            source: pairs.iter().map(|p| p.1).collect(),
        }
    }
}

pub(super) struct CholeskyState {
    pub(super) symbolic: SymbolicCholesky<usize>,
    pub(super) l_values: Vec<f64>,
    /// Sum over columns of `(nnz of column of L)^2`, fixed by the symbolic structure.
    pub(super) flops: f64,
}

impl LinearSolver {
    /// Symbolic Cholesky with AMD (`perm = None`) or the permutation `(perm, perm_inv)`.
    pub(super) fn build_cholesky(
        &mut self,
        perm: Option<super::ordering::PermPair>,
    ) -> Result<(), NewtonError> {
        let ordering = match &perm {
            None => SymmetricOrdering::Amd,
            Some((fwd, inv)) => SymmetricOrdering::Custom(PermRef::new_checked(fwd, inv, self.n)),
        };
        let symbolic = factorize_symbolic_cholesky(
            self.symbolic_matrix(),
            Side::Lower,
            ordering,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SUPERNODAL_THRESHOLD,
                ..Default::default()
            },
        )
        .map_err(symbolic_err)?;
        self.stats.symbolic_analyses += 1;
        let req = cholesky_scratch(&symbolic, self.par, false);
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
    pub(super) fn try_llt(&mut self, values: &[f64]) -> bool {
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
            self.par,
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

    pub(super) fn try_ldlt(&mut self, values: &[f64], max_abs: f64) -> bool {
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
                self.par,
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
}

/// Scratch of the `f64` factorizations and solve (and the `f32` ones with `mixed`) at `par`.
pub(super) fn cholesky_scratch(
    symbolic: &SymbolicCholesky<usize>,
    par: Par,
    mixed: bool,
) -> StackReq {
    let f64_req = StackReq::any_of(&[
        symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
        symbolic.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()),
        symbolic.solve_in_place_scratch::<f64>(1, par),
    ]);
    if !mixed {
        return f64_req;
    }
    let supernodal_f32 = match symbolic.raw() {
        SymbolicCholeskyRaw::Supernodal(s) => {
            supernodal::factorize_supernodal_numeric_llt_scratch::<usize, f32>(
                s,
                par,
                Default::default(),
            )
        }
        SymbolicCholeskyRaw::Simplicial(_) => StackReq::EMPTY,
    };
    StackReq::any_of(&[
        f64_req,
        symbolic.factorize_numeric_llt_scratch::<f32>(par, Default::default()),
        supernodal_f32,
        symbolic.solve_in_place_scratch::<f32>(1, par),
    ])
}

pub(super) fn cholesky_flops(symbolic: &SymbolicCholesky<usize>) -> f64 {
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
