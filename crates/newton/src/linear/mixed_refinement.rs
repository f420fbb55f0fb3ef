//! Mixed precision: an `f32` Cholesky factor of the `f64` matrix and its iterative refinement.
//!
//! Iterative refinement (Wilkinson; Higham, *Accuracy and Stability of Numerical Algorithms*,
//! 2nd ed., ch. 12): with `x_0 = 0`, `r_k = b - A x_k` in `f64`, `x_{k+1} = x_k + M^-1 r_k`
//! where `M = L L^T` is the `f32` factor of `A`. The error contracts by about
//! `cond(A) * eps_f32` per step, so it converges while `cond(A) << 1 / eps_f32 ~ 1.7e7`. The
//! stopping test is the componentwise (Oettli-Prager) backward error
//! `omega = max_i |r_i| / (|A| |x| + |b|)_i` (Higham ch. 7.2), as in LAPACK's `xPORFS`: done
//! at `omega <=` [`MIXED_BACKWARD_ERROR_TARGET`] (`f64` round-off), or when a step fails to
//! halve `omega` (the residual's own round-off floor) with `omega <=`
//! [`MIXED_BACKWARD_ERROR_TOL`]; a step that fails to halve `omega` above that, or
//! [`MAX_REFINEMENT_STEPS`] steps, is a stall (the caller falls back to an `f64` factor).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::cholesky::{supernodal, LltRef, SymbolicCholeskyRaw};
use faer::sparse::SparseColMatRef;
use faer::{Conj, MatMut, Par};

use super::cholesky::CholeskyFactor;
use super::csc::{square_pattern, CscPattern};
use super::iterative::{refine, IterWork, Refinement, Stop};

/// Mixed-precision refinement stops as converged when the componentwise backward error
/// `omega = max_i |b - A x|_i / (|A| |x| + |b|)_i` is at most this, `2^-51 = 4u` (`u` the unit
/// round-off of `f64`): the `f64` Cholesky solve of a diagonal matrix (a rounded square root and
/// two divisions) is within `3u` of the exact solution, and a row's computed residual carries
/// round-off of about `u` times the square root of its nonzeros, so below `4u` another step
/// cannot be told from noise (LAPACK's `xPORFS` stops at `u`, or on a step that fails to halve).
pub const MIXED_BACKWARD_ERROR_TARGET: f64 = 2.0 * f64::EPSILON;

/// When a refinement step fails to halve `omega` (the computed residual has reached its own
/// round-off floor, about `u` times the square root of a row's nonzeros), the solve is accepted if
/// `omega` is at most this, and falls back to the `f64` factorization otherwise. `1e-15 = 9u`:
/// the `f64` Cholesky solve of cloth matrices reaches `omega` of `4e-16` (cloth-8) to `1.1e-15`
/// (cloth-64), also with rows of 1 and 1e8 (docs/newton.md, "Mixed precision: the componentwise
/// stop"), so a mixed solution accepted here has the `f64` solve's backward error in every
/// component, however badly the rows are scaled.
pub const MIXED_BACKWARD_ERROR_TOL: f64 = 1e-15;

/// Refinement steps (corrections after the first `f32` solve) before a mixed solve falls back
/// to the `f64` factorization.
pub const MAX_REFINEMENT_STEPS: usize = 10;

/// The lower triangle of `P A P^T` (`P` the symbolic analysis's ordering) as a compressed-column
/// pattern, with the slot of `A` each entry comes from: one gather per factorization
/// (`a_perm[k] = values[source[k]] as f32`) replaces the `f64` to `f32` copy of the values and
/// faer's `permute_self_adjoint_to_unsorted` (a counting sort per call) of the mixed-precision
/// supernodal factorization, which then calls faer's low-level supernodal `LL^T` directly.
struct PermutedLower {
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// `source[k]`: the slot of `A` (lower triangle, `row >= col`) entry `k` holds.
    source: Vec<usize>,
}

impl PermutedLower {
    /// Built at set-up from `A`'s pattern and `perm_inv` (old index -> new index); rows sorted
    /// within each column.
    fn new(n: usize, col_ptr: &[usize], row_idx: &[usize], perm_inv: &[usize]) -> Self {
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

/// The `f32` factor of mixed precision and the copies of the matrix it refines against.
pub(super) struct MixedRefinement {
    /// `f32` values of the factor, on the `f64` Cholesky's symbolic structure.
    l32: Vec<f32>,
    /// The matrix of the last `factorize`, rounded to `f32` (what the `f32` factorization reads):
    /// in slot order, or, with `permuted`, the lower triangle of `P A P^T` in its order.
    a32: Vec<f32>,
    /// The gather into the permuted lower triangle (supernodal symbolic analyses).
    permuted: Option<PermutedLower>,
    /// The matrix of the last `factorize` in `f64` (residuals; refactorized on a fallback).
    a: Vec<f64>,
    /// `f32` right-hand side / correction.
    w: Vec<f32>,
}

impl MixedRefinement {
    /// The buffers for `cholesky`'s structure on `pattern`, and the gather into the permuted
    /// lower triangle when the analysis is supernodal and permuted.
    pub(super) fn new(pattern: &CscPattern, cholesky: &CholeskyFactor) -> Self {
        let symbolic = cholesky.symbolic();
        let permuted = match (symbolic.raw(), symbolic.perm()) {
            (SymbolicCholeskyRaw::Supernodal(_), Some(perm)) => Some(PermutedLower::new(
                pattern.n,
                &pattern.col_ptr,
                &pattern.row_idx,
                perm.arrays().1,
            )),
            _ => None,
        };
        let a32_len = permuted.as_ref().map_or(pattern.nnz(), |p| p.source.len());
        Self {
            l32: vec![0.0; symbolic.len_val()],
            a32: vec![0.0; a32_len],
            permuted,
            a: vec![0.0; pattern.nnz()],
            w: vec![0.0; pattern.n],
        }
    }

    /// Scratch of the `f32` factorizations at `par` and of an `f32` solve.
    pub(super) fn scratch(cholesky: &CholeskyFactor, par: Par) -> StackReq {
        let symbolic = cholesky.symbolic();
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
            symbolic.factorize_numeric_llt_scratch::<f32>(par, Default::default()),
            supernodal_f32,
            symbolic.solve_in_place_scratch::<f32>(1, par),
        ])
    }

    /// Copies `values` into the mixed state: `f64` in slot order, `f32` in slot order or
    /// gathered straight into the permuted lower triangle.
    pub(super) fn store_matrix(&mut self, values: &[f64]) {
        self.a.copy_from_slice(values);
        match &self.permuted {
            Some(p) => {
                for (a32, &s) in self.a32.iter_mut().zip(&p.source) {
                    *a32 = values[s] as f32;
                }
            }
            None => {
                for (a32, &v) in self.a32.iter_mut().zip(values) {
                    *a32 = v as f32;
                }
            }
        }
    }

    /// `f32` Cholesky of the matrix stored by [`store_matrix`](Self::store_matrix); false if it
    /// is not positive definite in `f32` or the factor is not finite.
    pub(super) fn try_factorize(
        &mut self,
        pattern: &CscPattern,
        cholesky: &CholeskyFactor,
        par: Par,
        mem: &mut MemBuffer,
    ) -> bool {
        let symbolic = cholesky.symbolic();
        let stack = MemStack::new(mem);
        let ok = match (symbolic.raw(), &self.permuted) {
            (SymbolicCholeskyRaw::Supernodal(sn), Some(p)) => {
                let permuted = square_pattern(pattern.n, &p.col_ptr, &p.row_idx);
                supernodal::factorize_supernodal_numeric_llt::<usize, f32>(
                    &mut self.l32,
                    SparseColMatRef::new(permuted, &self.a32[..]),
                    Default::default(),
                    sn,
                    par,
                    stack,
                    Default::default(),
                )
                .is_ok()
            }
            _ => symbolic
                .factorize_numeric_llt::<f32>(
                    &mut self.l32,
                    SparseColMatRef::new(pattern.symbolic(), &self.a32[..]),
                    faer::Side::Lower,
                    Default::default(),
                    par,
                    stack,
                    Default::default(),
                )
                .is_ok(),
        };
        ok && self.l32.iter().all(|v| v.is_finite())
    }

    /// `x <- M^-1 x` with the `f32` factor (rounding `x` to `f32` and back).
    pub(super) fn apply(&mut self, cholesky: &CholeskyFactor, x: &mut [f64], mem: &mut MemBuffer) {
        apply_f32(cholesky, &self.l32, &mut self.w, x, mem);
    }

    /// Refines `rhs` (copied to `work.b`) to the solution of the stored `f64` matrix with the
    /// `f32` factor, until the componentwise stop (module docs) or a stall.
    pub(super) fn solve(
        &mut self,
        pattern: &CscPattern,
        cholesky: &CholeskyFactor,
        work: &mut IterWork,
        rhs: &mut [f64],
        mem: &mut MemBuffer,
    ) -> Refinement {
        work.b.copy_from_slice(rhs);
        let (l32, w) = (&self.l32, &mut self.w);
        let stop = (Stop::Componentwise, MAX_REFINEMENT_STEPS);
        refine(pattern, &self.a, work, rhs, stop, |z| {
            apply_f32(cholesky, l32, w, z, mem)
        })
    }

    /// The stored `f64` matrix, taken out for a fallback factorization (give it back with
    /// [`restore_matrix`](Self::restore_matrix)).
    pub(super) fn take_matrix(&mut self) -> Vec<f64> {
        std::mem::take(&mut self.a)
    }

    /// Puts back the matrix of [`take_matrix`](Self::take_matrix).
    pub(super) fn restore_matrix(&mut self, a: Vec<f64>) {
        self.a = a;
    }
}

/// `x <- (L L^T)^-1 x` with the `f32` values `l32` on `cholesky`'s structure, `w` the `f32` copy.
fn apply_f32(
    cholesky: &CholeskyFactor,
    l32: &[f32],
    w: &mut [f32],
    x: &mut [f64],
    mem: &mut MemBuffer,
) {
    for (w, &v) in w.iter_mut().zip(x.iter()) {
        *w = v as f32;
    }
    let n = w.len();
    LltRef::new(cholesky.symbolic(), l32).solve_in_place_with_conj(
        Conj::No,
        MatMut::from_column_major_slice_mut(w, n, 1),
        Par::Seq,
        MemStack::new(mem),
    );
    for (v, &w) in x.iter_mut().zip(w.iter()) {
        *v = f64::from(w);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{FactorPrecision, LinearSolver, MatrixKind, SparsePattern};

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
        let c = ls.cholesky.as_ref().unwrap();
        let mut l32 = vec![0.0f32; c.symbolic().len_val()];
        let mut mem = MemBuffer::new(MixedRefinement::scratch(c, Par::Seq));
        c.symbolic()
            .factorize_numeric_llt::<f32>(
                &mut l32,
                faer::sparse::SparseColMatRef::new(ls.pattern.symbolic(), &a32[..]),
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
