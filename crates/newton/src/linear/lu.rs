//! Sparse LU with partial pivoting (simplicial or supernodal), the fallback of the symmetric path.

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
use faer::sparse::SparseColMatRef;
use faer::{Conj, MatMut, Par, Side};

use super::{
    square_pattern, symbolic_err, LinearSolver, MatrixKind, LU_PIVOT_TOL_PER_DIM,
    LU_SUPERNODAL_RATIO,
};
use crate::NewtonError;

pub(super) struct LuState {
    pub(super) col_perm_fwd: Vec<usize>,
    pub(super) col_perm_inv: Vec<usize>,
    pub(super) row_perm_fwd: Vec<usize>,
    pub(super) row_perm_inv: Vec<usize>,
    pub(super) numeric: LuNumeric,
    /// SPD fallback only (where the caller may have written just the lower triangle): for each
    /// slot, the slot holding its value (itself on and below the diagonal, the transposed slot
    /// above), and the full values gathered through it.
    pub(super) mirror: Option<(Vec<usize>, Vec<f64>)>,
}

pub(super) enum LuNumeric {
    Simplicial {
        lu: SimplicialLu<usize, f64>,
        /// Scratch: entries per row of `U` (for the flop count).
        u_row_count: Vec<usize>,
    },
    Supernodal(Box<SupernodalState>),
}

pub(super) struct SupernodalState {
    pub(super) symbolic: SymbolicSupernodalLu<usize>,
    pub(super) lu: SupernodalLu<usize, f64>,
    /// Pattern of `A^T` (CSC of the transpose) and, for each of its slots, the slot of `A` holding
    /// the same entry: faer's supernodal LU reads `A` by columns and by rows, and the transposed
    /// values are gathered in O(nnz) per factorization instead of re-transposing.
    pub(super) at_col_ptr: Vec<usize>,
    pub(super) at_row_idx: Vec<usize>,
    pub(super) at_src: Vec<usize>,
    pub(super) at_val: Vec<f64>,
    /// Fixed pseudo-random right-hand side of the probe solve and its result buffer.
    pub(super) probe_rhs: Vec<f64>,
    pub(super) probe: Vec<f64>,
    /// LU flops without pivoting on the structure of `A + A^T` in the column order (estimate).
    pub(super) flops: f64,
}

impl LinearSolver {
    /// LU symbolic analysis: COLAMD column ordering, column elimination tree and column counts of
    /// `A^T A`, faer's flop-ratio heuristic for simplicial vs supernodal, and the supernodal
    /// symbolic structure (supernode partition) when supernodal. Done once per pattern.
    pub(super) fn build_lu(&mut self) -> Result<(), NewtonError> {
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
                supernodal_lu_solve_scratch::<usize, f64>(n, self.rhs_columns, Par::Seq),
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
                simplicial_lu_solve_scratch::<usize, f64>(n, self.rhs_columns, Par::Seq),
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
            mirror: (self.kind == MatrixKind::SymmetricPositiveDefinite).then(|| {
                (
                    mirror_slots(n, &self.col_ptr, &self.row_idx),
                    vec![0.0; nnz],
                )
            }),
        });
        self.grow_mem(req);
        Ok(())
    }
    /// LU of `values` (of their lower triangle mirrored, for an SPD solver).
    pub(super) fn factorize_lu(&mut self, values: &[f64], max_abs: f64) -> Result<(), NewtonError> {
        let st = self.lu.as_mut().expect("LU state");
        match st.mirror.take() {
            Some((src, mut full)) => {
                for (d, &s) in full.iter_mut().zip(&src) {
                    *d = values[s];
                }
                let result = self.factorize_lu_full(&full, max_abs);
                self.lu.as_mut().expect("LU state").mirror = Some((src, full));
                result
            }
            None => self.factorize_lu_full(values, max_abs),
        }
    }

    fn factorize_lu_full(&mut self, values: &[f64], max_abs: f64) -> Result<(), NewtonError> {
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
}

/// Scratch of an LU solve with `ncols` right-hand sides.
pub(super) fn lu_solve_scratch(numeric: &LuNumeric, n: usize, ncols: usize) -> StackReq {
    match numeric {
        LuNumeric::Simplicial { .. } => {
            simplicial_lu_solve_scratch::<usize, f64>(n, ncols, Par::Seq)
        }
        LuNumeric::Supernodal(_) => supernodal_lu_solve_scratch::<usize, f64>(n, ncols, Par::Seq),
    }
}

pub(super) fn lu_err(e: LuError) -> NewtonError {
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
pub(super) fn check_simplicial_lu(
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

/// For each slot `(i, j)` of a structurally symmetric pattern: itself if `i >= j`, else the slot of `(j, i)`.
pub(super) fn mirror_slots(n: usize, col_ptr: &[usize], row_idx: &[usize]) -> Vec<usize> {
    let (_, _, at_src) = transpose_pattern(n, col_ptr, row_idx);
    // The transpose of a symmetric pattern has the same slots; slot s of A^T holds A's entry
    // (j, i) for A's slot s = (i, j).
    let mut src = vec![0usize; row_idx.len()];
    for j in 0..n {
        for s in col_ptr[j]..col_ptr[j + 1] {
            src[s] = if row_idx[s] >= j { s } else { at_src[s] };
        }
    }
    src
}

/// CSC pattern of the transpose and, per transposed slot, the source slot in `A` (counting sort, O(nnz)).
pub(super) fn transpose_pattern(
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
pub(super) fn lu_flop_ratio(etree: &[isize], col_counts: &[usize], min_col: &[usize]) -> f64 {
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
pub(super) fn lu_flops_without_pivoting(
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
    use crate::{MatrixKind, SparsePattern};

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
}
