//! The linear solver's copy of the matrix pattern, and the products on values in its slot order.

use faer::sparse::SymbolicSparseColMatRef;

use super::MatrixKind;
use crate::{NewtonError, SparsePattern};

/// Denominators `(|A| |x| + |b|)_i` below this count as this in `omega` (so an exactly zero row,
/// `r_i = 0`, contributes 0): below `f64::MIN_POSITIVE / eps` the subnormal spacing exceeds `eps`
/// of the denominator, and a residual there is round-off (LAPACK's `safe2`, without its factor
/// `nz`).
const OMEGA_SAFE_DENOMINATOR: f64 = f64::MIN_POSITIVE / f64::EPSILON;

/// The `n x n` compressed-column pattern a solver was built for, and which entries its
/// factorizations and products read: the lower triangle (`row >= col`) for an SPD solver, every
/// entry for a general one.
pub(super) struct CscPattern {
    /// Matrix dimension.
    pub(super) n: usize,
    /// Column pointers (`n + 1`).
    pub(super) col_ptr: Vec<usize>,
    /// Row index of each slot, sorted within each column.
    pub(super) row_idx: Vec<usize>,
    /// True for an SPD solver: `a_ij` with `i > j` stands for both `(i, j)` and `(j, i)`.
    pub(super) lower_only: bool,
}

/// The `n x n` CSC pattern over borrowed column pointers and row indices (a free function, so
/// the borrow stays on those slices while other buffers are borrowed mutably).
pub(super) fn square_pattern<'a>(
    n: usize,
    col_ptr: &'a [usize],
    row_idx: &'a [usize],
) -> SymbolicSparseColMatRef<'a, usize> {
    SymbolicSparseColMatRef::new_checked(n, n, col_ptr, None, row_idx)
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

impl CscPattern {
    /// A copy of `pattern` for a solver of `kind`.
    pub(super) fn new(pattern: &SparsePattern, kind: MatrixKind) -> Self {
        Self {
            n: pattern.dim(),
            col_ptr: pattern.col_ptr().to_vec(),
            row_idx: pattern.row_idx().to_vec(),
            lower_only: kind == MatrixKind::SymmetricPositiveDefinite,
        }
    }

    /// Number of slots.
    pub(super) fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// The pattern as faer's symbolic matrix.
    pub(super) fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        square_pattern(self.n, &self.col_ptr, &self.row_idx)
    }

    /// Checks lengths and finiteness; returns `max|a_ij|` over the entries the factorization
    /// reads (the lower triangle for SPD).
    pub(super) fn check_values(&self, values: &[f64]) -> Result<f64, NewtonError> {
        NewtonError::check_len("matrix values (nnz)", self.row_idx.len(), values.len())?;
        let mut max_abs = 0.0f64;
        for j in 0..self.n {
            let range = self.col_ptr[j]..self.col_ptr[j + 1];
            for (&i, &v) in self.row_idx[range.clone()].iter().zip(&values[range]) {
                if self.lower_only && i < j {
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

    /// `y = A x` for `values` in slot order: for an SPD solver only the lower triangle is read
    /// (`a_ij` with `i > j` stands for both `(i, j)` and `(j, i)`), otherwise the full matrix.
    pub(super) fn mul(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        for j in 0..self.n {
            let range = self.col_ptr[j]..self.col_ptr[j + 1];
            let xj = x[j];
            let mut yj = 0.0;
            for (&i, &a) in self.row_idx[range.clone()].iter().zip(&values[range]) {
                if !self.lower_only {
                    y[i] += a * xj;
                } else if i > j {
                    y[i] += a * xj;
                    yj += a * x[i];
                } else if i == j {
                    yj += a * xj;
                }
            }
            y[j] += yj;
        }
    }

    /// `r = b - A x`; returns `|r|_inf`.
    pub(super) fn residual(&self, values: &[f64], x: &[f64], b: &[f64], r: &mut [f64]) -> f64 {
        self.mul(values, x, r);
        let mut m = 0.0f64;
        for (ri, &bi) in r.iter_mut().zip(b) {
            *ri = bi - *ri;
            m = m.max(ri.abs());
        }
        m
    }

    /// `r = b - A x` and `omega = max_i |r_i| / (|A| |x| + |b|)_i` (the componentwise backward
    /// error, zero denominators guarded by [`OMEGA_SAFE_DENOMINATOR`]), in one pass over `A`
    /// (lower triangle only for SPD); `s` is scratch for `|A| |x|`.
    pub(super) fn residual_componentwise(
        &self,
        values: &[f64],
        x: &[f64],
        b: &[f64],
        r: &mut [f64],
        s: &mut [f64],
    ) -> f64 {
        r.fill(0.0);
        s.fill(0.0);
        for j in 0..self.n {
            let range = self.col_ptr[j]..self.col_ptr[j + 1];
            let xj = x[j];
            let (mut rj, mut sj) = (0.0, 0.0);
            for (&i, &a) in self.row_idx[range.clone()].iter().zip(&values[range]) {
                if !self.lower_only {
                    r[i] += a * xj;
                    s[i] += (a * xj).abs();
                } else if i > j {
                    r[i] += a * xj;
                    s[i] += (a * xj).abs();
                    rj += a * x[i];
                    sj += (a * x[i]).abs();
                } else if i == j {
                    rj += a * xj;
                    sj += (a * xj).abs();
                }
            }
            r[j] += rj;
            s[j] += sj;
        }
        let mut omega = 0.0f64;
        for ((ri, &si), &bi) in r.iter_mut().zip(s.iter()).zip(b) {
            *ri = bi - *ri;
            let denominator = (si + bi.abs()).max(OMEGA_SAFE_DENOMINATOR);
            omega = omega.max(ri.abs() / denominator);
        }
        omega
    }
}
