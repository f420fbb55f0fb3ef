//! The sparse LU factor with partial pivoting (simplicial or supernodal): the factorization of
//! general matrices and the last fallback of the symmetric path.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering,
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

use super::csc::{mirror_slots, square_pattern, transpose_pattern, CscPattern};
use super::symbolic_err;
use crate::NewtonError;

/// An LU pivot `u_jj` is reported singular when `|u_jj| <= n * f64::EPSILON * max|A|`.
///
/// Because faer does not expose the supernodal LU factors, this pivot test of the simplicial LU
/// is replaced there by a probe solve with a fixed pseudo-random `b` (`|b_i|` in `[0.5, 1.5)`):
/// the factorization is rejected as singular when `x = A^-1 b` is not finite or
/// `max|A| * |x|_inf * n * eps >= |b|_inf` (a small pivot `d` gives `|x| ~ |b| / d`). It costs
/// one extra solve per factorization (about 5% of the factorization at cloth-64).
pub const LU_PIVOT_TOL_PER_DIM: f64 = f64::EPSILON;

/// faer's heuristic for choosing the supernodal LU: the ratio of the (George-Ng upper bound)
/// factorization flops to the factor entries, `flops / nnz > LU_SUPERNODAL_RATIO` (faer's
/// `SupernodalThreshold::AUTO` times its internal factor 40, replicated here).
const LU_SUPERNODAL_RATIO: f64 = 40.0;

/// The LU symbolic analysis (COLAMD column ordering and, for supernodal builds, the supernode
/// partition), the pivot sequence of the last factorization and its numeric factors.
pub(super) struct LuFactor {
    col_perm_fwd: Vec<usize>,
    col_perm_inv: Vec<usize>,
    row_perm_fwd: Vec<usize>,
    row_perm_inv: Vec<usize>,
    numeric: LuNumeric,
    /// SPD fallback only (where the caller may have written just the lower triangle): for each
    /// slot, the slot holding its value (itself on and below the diagonal, the transposed slot
    /// above), and the full values gathered through it.
    mirror: Option<(Vec<usize>, Vec<f64>)>,
}

/// The numeric LU: simplicial (small or very sparse factors) or supernodal.
enum LuNumeric {
    Simplicial {
        lu: SimplicialLu<usize, f64>,
        /// Scratch: entries per row of `U` (for the flop count).
        u_row_count: Vec<usize>,
    },
    Supernodal(Box<SupernodalState>),
}

/// The supernodal LU, its symbolic structure and what each factorization gathers into.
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

/// The column analysis of the LU: the COLAMD ordering and, when faer's flop-ratio heuristic
/// picks the supernodal LU, its symbolic structure.
struct ColumnAnalysis {
    col_perm_fwd: Vec<usize>,
    col_perm_inv: Vec<usize>,
    /// `Some` for a supernodal LU.
    supernodal: Option<SymbolicSupernodalLu<usize>>,
}

impl ColumnAnalysis {
    /// COLAMD on `a`, the column elimination tree and column counts of `A^T A` (`at` the
    /// pattern of the transpose), the simplicial-or-supernodal choice and the supernode
    /// partition; `mem` holds every step's scratch.
    fn new(
        a: SymbolicSparseColMatRef<'_, usize>,
        at: SymbolicSparseColMatRef<'_, usize>,
        mem: &mut MemBuffer,
    ) -> Result<Self, NewtonError> {
        let n = a.ncols();
        let mut col_perm_fwd = vec![0usize; n];
        let mut col_perm_inv = vec![0usize; n];
        let mut etree = vec![0usize; n];
        let mut post = vec![0usize; n];
        let mut col_counts = vec![0usize; n];
        let mut min_col = vec![0usize; n];
        colamd::order(
            &mut col_perm_fwd,
            &mut col_perm_inv,
            a,
            colamd::Control::default(),
            MemStack::new(mem),
        )
        .map_err(symbolic_err)?;
        let col_perm = PermRef::new_checked(&col_perm_fwd, &col_perm_inv, n);
        let etree_ref = qr::col_etree(a, Some(col_perm), &mut etree, MemStack::new(mem));
        qr::postorder(&mut post, etree_ref, MemStack::new(mem));
        qr::column_counts_ata(
            &mut col_counts,
            &mut min_col,
            at,
            Some(col_perm),
            etree_ref,
            &post,
            MemStack::new(mem),
        );
        let ratio = lu_flop_ratio(etree_ref.into_inner(), &col_counts, &min_col);
        let supernodal = if ratio > LU_SUPERNODAL_RATIO {
            let symbolic = factorize_supernodal_symbolic_lu(
                a,
                Some(col_perm),
                &min_col,
                etree_ref,
                &col_counts,
                MemStack::new(mem),
                Default::default(),
            )
            .map_err(symbolic_err)?;
            Some(symbolic)
        } else {
            None
        };
        Ok(Self {
            col_perm_fwd,
            col_perm_inv,
            supernodal,
        })
    }
}

/// The fixed right-hand side of the supernodal LU's probe solve: `|b_i|` uniform in `[0.5, 1.5)`
/// with a random sign, from a fixed-seed linear congruential generator.
fn probe_rhs(n: usize) -> Vec<f64> {
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    (0..n)
        .map(|_| {
            seed = seed
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let u = (seed >> 11) as f64 / (1u64 << 53) as f64;
            if seed & 1 == 0 {
                0.5 + u
            } else {
                -0.5 - u
            }
        })
        .collect()
}

impl LuFactor {
    /// LU symbolic analysis: COLAMD column ordering, column elimination tree and column counts of
    /// `A^T A`, faer's flop-ratio heuristic for simplicial vs supernodal, and the supernodal
    /// symbolic structure (supernode partition) when supernodal. Done once per pattern; `mirror`
    /// (an SPD solver's fallback) reads the upper triangle from the lower one.
    pub(super) fn new(pattern: &CscPattern, mirror: bool) -> Result<Self, NewtonError> {
        let n = pattern.n;
        let nnz = pattern.nnz();
        let (at_col_ptr, at_row_idx, at_src) =
            transpose_pattern(n, &pattern.col_ptr, &pattern.row_idx);
        let mut sym_mem = MemBuffer::new(StackReq::any_of(&[
            colamd::order_scratch::<usize>(n, n, nnz),
            qr::col_etree_scratch::<usize>(n, n),
            qr::postorder_scratch::<usize>(n),
            qr::column_counts_aat_scratch::<usize>(n, n),
            factorize_supernodal_symbolic_lu_scratch::<usize>(n, n),
        ]));
        let a = pattern.symbolic();
        let at = square_pattern(n, &at_col_ptr, &at_row_idx);
        let columns = ColumnAnalysis::new(a, at, &mut sym_mem)?;
        let col_perm = PermRef::new_checked(&columns.col_perm_fwd, &columns.col_perm_inv, n);
        let numeric = if let Some(symbolic) = columns.supernodal {
            let flops = lu_flops_without_pivoting(
                n,
                (&pattern.col_ptr, &pattern.row_idx),
                (&at_col_ptr, &at_row_idx),
                col_perm,
            )?;
            LuNumeric::Supernodal(Box::new(SupernodalState {
                symbolic,
                lu: SupernodalLu::new(),
                at_val: vec![0.0; nnz],
                at_col_ptr,
                at_row_idx,
                at_src,
                probe_rhs: probe_rhs(n),
                probe: vec![0.0; n],
                flops,
            }))
        } else {
            LuNumeric::Simplicial {
                lu: SimplicialLu::new(),
                u_row_count: vec![0; n],
            }
        };
        Ok(Self {
            col_perm_fwd: columns.col_perm_fwd,
            col_perm_inv: columns.col_perm_inv,
            row_perm_fwd: vec![0; n],
            row_perm_inv: vec![0; n],
            numeric,
            mirror: mirror.then(|| {
                (
                    mirror_slots(n, &pattern.col_ptr, &pattern.row_idx),
                    vec![0.0; nnz],
                )
            }),
        })
    }

    /// True when the symbolic analysis chose faer's supernodal LU.
    pub(super) fn is_supernodal(&self) -> bool {
        matches!(self.numeric, LuNumeric::Supernodal(_))
    }

    /// Scratch of a factorization and of a solve with `ncols` right-hand sides.
    pub(super) fn scratch(&self, ncols: usize) -> StackReq {
        let n = self.col_perm_fwd.len();
        match &self.numeric {
            LuNumeric::Supernodal(sn) => StackReq::any_of(&[
                factorize_supernodal_numeric_lu_scratch::<usize, f64>(
                    &sn.symbolic,
                    Default::default(),
                ),
                supernodal_lu_solve_scratch::<usize, f64>(n, ncols, Par::Seq),
            ]),
            LuNumeric::Simplicial { .. } => StackReq::any_of(&[
                factorize_simplicial_numeric_lu_scratch::<usize, f64>(n, n),
                simplicial_lu_solve_scratch::<usize, f64>(n, ncols, Par::Seq),
            ]),
        }
    }

    /// LU of `values` (of their lower triangle mirrored, for an SPD solver); returns its flops.
    pub(super) fn factorize(
        &mut self,
        pattern: &CscPattern,
        values: &[f64],
        max_abs: f64,
        mem: &mut MemBuffer,
    ) -> Result<f64, NewtonError> {
        match self.mirror.take() {
            Some((src, mut full)) => {
                for (d, &s) in full.iter_mut().zip(&src) {
                    *d = values[s];
                }
                let result = self.factorize_full(pattern, &full, max_abs, mem);
                self.mirror = Some((src, full));
                result
            }
            None => self.factorize_full(pattern, values, max_abs, mem),
        }
    }

    /// LU of the full matrix `values` with the pivot checks; returns its flops.
    fn factorize_full(
        &mut self,
        pattern: &CscPattern,
        values: &[f64],
        max_abs: f64,
        mem: &mut MemBuffer,
    ) -> Result<f64, NewtonError> {
        let n = pattern.n;
        let a = SparseColMatRef::new(pattern.symbolic(), values);
        let col_perm = PermRef::new_checked(&self.col_perm_fwd, &self.col_perm_inv, n);
        let tol = n as f64 * LU_PIVOT_TOL_PER_DIM * max_abs;
        match &mut self.numeric {
            LuNumeric::Simplicial { lu, u_row_count } => {
                factorize_simplicial_numeric_lu(
                    &mut self.row_perm_fwd,
                    &mut self.row_perm_inv,
                    lu,
                    a,
                    col_perm,
                    MemStack::new(mem),
                )
                .map_err(lu_err)?;
                check_simplicial_lu(lu, u_row_count, tol)
            }
            LuNumeric::Supernodal(sn) => {
                let row_perm = (&mut self.row_perm_fwd[..], &mut self.row_perm_inv[..]);
                sn.factorize(a, values, row_perm, col_perm, mem)?;
                let row_perm = PermRef::new_checked(&self.row_perm_fwd, &self.row_perm_inv, n);
                sn.probe_pivots(row_perm, col_perm, tol, max_abs, mem)?;
                Ok(sn.flops)
            }
        }
    }

    /// `x <- A^-1 x` for the `n x ncols` column-major `x`, each column with the bits of a
    /// one-column solve: the simplicial LU solves all columns in one call; the supernodal one
    /// column by column, since faer's blocked multi-column kernels change the last bits.
    pub(super) fn solve(&self, x: &mut [f64], ncols: usize, mem: &mut MemBuffer) {
        let n = self.col_perm_fwd.len();
        if ncols > 1 && self.is_supernodal() {
            for column in x.chunks_exact_mut(n) {
                self.solve(column, 1, mem);
            }
            return;
        }
        let row_perm = PermRef::new_checked(&self.row_perm_fwd, &self.row_perm_inv, n);
        let col_perm = PermRef::new_checked(&self.col_perm_fwd, &self.col_perm_inv, n);
        let x = MatMut::from_column_major_slice_mut(x, n, ncols);
        let stack = MemStack::new(mem);
        match &self.numeric {
            LuNumeric::Simplicial { lu, .. } => {
                lu.solve_in_place_with_conj(row_perm, col_perm, Conj::No, x, Par::Seq, stack)
            }
            LuNumeric::Supernodal(sn) => {
                sn.lu
                    .solve_in_place_with_conj(row_perm, col_perm, Conj::No, x, Par::Seq, stack)
            }
        }
    }
}

impl SupernodalState {
    /// Numeric supernodal LU of `a` (`values` its slot values), writing the row pivots.
    fn factorize(
        &mut self,
        a: SparseColMatRef<'_, usize, f64>,
        values: &[f64],
        (row_perm_fwd, row_perm_inv): (&mut [usize], &mut [usize]),
        col_perm: PermRef<'_, usize>,
        mem: &mut MemBuffer,
    ) -> Result<(), NewtonError> {
        for (dst, &src) in self.at_val.iter_mut().zip(&self.at_src) {
            *dst = values[src];
        }
        let n = a.ncols();
        let at = SparseColMatRef::new(
            square_pattern(n, &self.at_col_ptr, &self.at_row_idx),
            &self.at_val[..],
        );
        factorize_supernodal_numeric_lu(
            row_perm_fwd,
            row_perm_inv,
            &mut self.lu,
            a,
            at,
            col_perm,
            &self.symbolic,
            Par::Seq,
            MemStack::new(mem),
            Default::default(),
        )
        .map_err(lu_err)?;
        Ok(())
    }

    /// faer keeps the supernodal factors private, so the pivot test is done on a probe solve:
    /// a pivot `|u_jj| <= tol` makes `|A^-1 b| >= |b| / tol` for a generic `b`.
    fn probe_pivots(
        &mut self,
        row_perm: PermRef<'_, usize>,
        col_perm: PermRef<'_, usize>,
        tol: f64,
        max_abs: f64,
        mem: &mut MemBuffer,
    ) -> Result<(), NewtonError> {
        let n = self.probe.len();
        self.probe.copy_from_slice(&self.probe_rhs);
        self.lu.solve_in_place_with_conj(
            row_perm,
            col_perm,
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut self.probe, n, 1),
            Par::Seq,
            MemStack::new(mem),
        );
        let mut x_max = 0.0f64;
        for (j, &x) in self.probe.iter().enumerate() {
            if !x.is_finite() {
                return Err(NewtonError::SingularJacobian {
                    iter: 0,
                    index: j,
                    detail: "LU factors are not finite (zero pivot)",
                });
            }
            x_max = x_max.max(x.abs());
        }
        let b_max = self.probe_rhs.iter().fold(0.0f64, |m, b| m.max(b.abs()));
        if x_max * tol >= b_max * max_abs {
            return Err(NewtonError::SingularJacobian {
                iter: 0,
                index: 0,
                detail: "LU probe solve: |A^-1 b| * n*eps*max|A| >= |b| (near-zero pivot)",
            });
        }
        Ok(())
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
    use crate::{LinearSolver, MatrixKind, SparsePattern};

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
        let a = &ls.pattern;
        let (at_cp, at_ri, _) = transpose_pattern(a.n, &a.col_ptr, &a.row_idx);
        let estimate = lu_flops_without_pivoting(
            a.n,
            (&a.col_ptr, &a.row_idx),
            (&at_cp, &at_ri),
            PermRef::new_checked(&st.col_perm_fwd, &st.col_perm_inv, a.n),
        )
        .unwrap();
        assert_eq!(ls.factor_flops(), estimate);
    }
}
