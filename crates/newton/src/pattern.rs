//! Fixed compressed-sparse-column sparsity pattern of a square matrix.

use crate::NewtonError;

/// Fixed sparsity pattern of a square `n x n` matrix, compressed sparse column, rows sorted, built once.
///
/// Values live outside the pattern in a `&[f64]` of length [`nnz`](Self::nnz), in *slot order*:
/// column by column, rows ascending within a column. [`slot`](Self::slot) maps `(row, col)` to
/// its index in that array.
///
/// ```
/// use timestep_newton::SparsePattern;
/// let p = SparsePattern::from_entries(2, &[(0, 0), (1, 1), (0, 1), (1, 0), (0, 0)])?;
/// assert_eq!((p.dim(), p.nnz()), (2, 4));
/// assert_eq!(p.slot(1, 0), Some(1)); // column 0 holds rows 0, 1
/// let mut y = [0.0; 2];
/// p.mul_vec(&[2.0, 1.0, 1.0, 3.0], &[1.0, 1.0], &mut y);
/// assert_eq!(y, [3.0, 4.0]);
/// # Ok::<(), timestep_newton::NewtonError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SparsePattern {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
}

impl SparsePattern {
    /// From (row, col) entries (duplicates merged) using sprs (`TriMat` -> CSC); errors on an out-of-range index.
    ///
    /// Returns [`NewtonError::EmptyPattern`] if `n == 0` or `entries` is empty.
    pub fn from_entries(n: usize, entries: &[(usize, usize)]) -> Result<Self, NewtonError> {
        if n == 0 || entries.is_empty() {
            return Err(NewtonError::EmptyPattern);
        }
        // Only the structure matters; the wrapping `u8` sum of duplicates is never read.
        let mut tri = sprs::TriMat::<WrappingU8>::with_capacity((n, n), entries.len());
        for &(row, col) in entries {
            if row >= n || col >= n {
                return Err(NewtonError::IndexOutOfRange { row, col, dim: n });
            }
            tri.add_triplet(row, col, WrappingU8(1));
        }
        let csc: sprs::CsMatI<WrappingU8, usize> = tri.to_csc();
        let (col_ptr, row_idx, _) = csc.into_raw_storage();
        let mut pattern = Self {
            n,
            col_ptr,
            row_idx,
        };
        pattern.sort_rows();
        Ok(pattern)
    }

    /// From compressed-column arrays already in canonical form (column `j` holds the rows
    /// `row_idx[col_ptr[j]..col_ptr[j + 1]]`, strictly ascending), checked in O(nnz) and kept
    /// as they are: the set-up path of assemblers that know their block structure (no triplet
    /// sort).
    ///
    /// Errors: [`NewtonError::EmptyPattern`] for `n == 0` or no entry,
    /// [`NewtonError::DimensionMismatch`] when `col_ptr` has not `n + 1` entries,
    /// [`NewtonError::InvalidPattern`] for pointers that do not start at 0, decrease or end
    /// elsewhere than `row_idx.len()`, or rows not strictly ascending, and
    /// [`NewtonError::IndexOutOfRange`] for a row `>= n`.
    ///
    /// ```
    /// use timestep_newton::SparsePattern;
    /// let p = SparsePattern::from_csc(2, vec![0, 2, 3], vec![0, 1, 1])?;
    /// assert_eq!(p, SparsePattern::from_entries(2, &[(0, 0), (1, 0), (1, 1)])?);
    /// # Ok::<(), timestep_newton::NewtonError>(())
    /// ```
    pub fn from_csc(
        n: usize,
        col_ptr: Vec<usize>,
        row_idx: Vec<usize>,
    ) -> Result<Self, NewtonError> {
        if n == 0 || row_idx.is_empty() {
            return Err(NewtonError::EmptyPattern);
        }
        if col_ptr.len() != n + 1 {
            return Err(NewtonError::DimensionMismatch {
                what: "column pointers (n + 1)",
                expected: n + 1,
                found: col_ptr.len(),
            });
        }
        let invalid = |col, detail| Err(NewtonError::InvalidPattern { col, detail });
        if col_ptr[0] != 0 {
            return invalid(0, "column pointers must start at 0");
        }
        if col_ptr[n] != row_idx.len() {
            return invalid(n - 1, "last column pointer must equal the number of rows");
        }
        for j in 0..n {
            if col_ptr[j + 1] < col_ptr[j] {
                return invalid(j, "column pointers decrease");
            }
            let rows = &row_idx[col_ptr[j]..col_ptr[j + 1]];
            if let Some(&row) = rows.iter().find(|&&r| r >= n) {
                return Err(NewtonError::IndexOutOfRange {
                    row,
                    col: j,
                    dim: n,
                });
            }
            if !rows.windows(2).all(|w| w[0] < w[1]) {
                return invalid(j, "rows not strictly ascending");
            }
        }
        Ok(Self {
            n,
            col_ptr,
            row_idx,
        })
    }

    /// Ensures rows are sorted within each column (sprs already does this; kept as a cheap guarantee).
    fn sort_rows(&mut self) {
        for j in 0..self.n {
            let col = &mut self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]];
            if !col.windows(2).all(|w| w[0] < w[1]) {
                col.sort_unstable();
            }
        }
    }

    /// Matrix dimension `n` (the matrix is `n x n`).
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Number of stored entries (length of the values array).
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Index into the values array of entry `(row, col)`, `None` if not in the pattern (binary search).
    pub fn slot(&self, row: usize, col: usize) -> Option<usize> {
        if row >= self.n || col >= self.n {
            return None;
        }
        let start = self.col_ptr[col];
        let rows = &self.row_idx[start..self.col_ptr[col + 1]];
        rows.binary_search(&row).ok().map(|k| start + k)
    }

    /// Column pointers (length `n + 1`); column `j` occupies slots `col_ptr[j]..col_ptr[j + 1]`.
    pub fn col_ptr(&self) -> &[usize] {
        &self.col_ptr
    }

    /// Row index of every slot (length `nnz`), ascending within each column.
    pub fn row_idx(&self) -> &[usize] {
        &self.row_idx
    }

    /// True if the pattern equals its transpose (required of `MatrixKind::SymmetricPositiveDefinite`).
    pub fn is_structurally_symmetric(&self) -> bool {
        self.first_asymmetric_entry().is_none()
    }

    /// The first entry `(row, col)` (column by column) whose mirror `(col, row)` is missing,
    /// `None` for a structurally symmetric pattern. O(nnz + n): the pattern is symmetric
    /// exactly when its transpose, built by a counting sort (rows come out ascending), has the
    /// same arrays.
    pub fn first_asymmetric_entry(&self) -> Option<(usize, usize)> {
        let n = self.n;
        let mut t_ptr = vec![0usize; n + 1];
        for &r in &self.row_idx {
            t_ptr[r + 1] += 1;
        }
        for i in 0..n {
            t_ptr[i + 1] += t_ptr[i];
        }
        if t_ptr == self.col_ptr {
            let mut next = t_ptr[..n].to_vec();
            let mut t_rows = vec![0usize; self.row_idx.len()];
            for j in 0..n {
                for &r in &self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]] {
                    t_rows[next[r]] = j;
                    next[r] += 1;
                }
            }
            if t_rows == self.row_idx {
                return None;
            }
        }
        // Not symmetric: find the first entry without a mirror (binary searches, error path).
        (0..n).find_map(|j| {
            self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]]
                .iter()
                .find(|&&i| self.slot(j, i).is_none())
                .map(|&i| (i, j))
        })
    }

    /// `y = A x` for `values` in slot order (for residual checks / tests); does not allocate.
    ///
    /// # Panics
    /// If `values.len() != nnz()` or `x`, `y` do not have length `dim()`.
    pub fn mul_vec(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        assert_eq!(values.len(), self.nnz(), "values length");
        assert_eq!(x.len(), self.n, "x length");
        assert_eq!(y.len(), self.n, "y length");
        y.fill(0.0);
        for (j, &xj) in x.iter().enumerate() {
            let range = self.col_ptr[j]..self.col_ptr[j + 1];
            for (&i, &v) in self.row_idx[range.clone()].iter().zip(&values[range]) {
                y[i] += v * xj;
            }
        }
    }
}

/// Structure-only scalar for sprs assembly: addition wraps so merging many duplicates never panics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct WrappingU8(u8);

impl core::ops::Add for WrappingU8 {
    type Output = Self;
    fn add(self, rhs: Self) -> Self {
        WrappingU8(self.0.wrapping_add(rhs.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicates_merged_and_rows_sorted() {
        let p = SparsePattern::from_entries(3, &[(2, 0), (0, 0), (2, 0), (1, 2), (0, 2)]).unwrap();
        assert_eq!(p.col_ptr(), &[0, 2, 2, 4]);
        assert_eq!(p.row_idx(), &[0, 2, 0, 1]);
        assert_eq!(p.slot(2, 0), Some(1));
        assert_eq!(p.slot(1, 1), None);
        assert_eq!(p.slot(5, 0), None);
        assert!(!p.is_structurally_symmetric());
    }

    #[test]
    fn from_csc_keeps_canonical_arrays_and_rejects_the_rest() {
        let entries = [(0, 0), (2, 0), (1, 1), (0, 2), (2, 2)];
        let p = SparsePattern::from_csc(3, vec![0, 2, 3, 5], vec![0, 2, 1, 0, 2]).unwrap();
        assert_eq!(p, SparsePattern::from_entries(3, &entries).unwrap());
        assert!(p.is_structurally_symmetric());
        let bad = |cp: Vec<usize>, ri: Vec<usize>| SparsePattern::from_csc(3, cp, ri).unwrap_err();
        assert!(matches!(
            bad(vec![0, 2, 3, 5], vec![2, 0, 1, 0, 2]),
            NewtonError::InvalidPattern { col: 0, .. }
        ));
        assert!(matches!(
            bad(vec![0, 2, 2, 5], vec![0, 2, 0, 0, 2]),
            NewtonError::InvalidPattern { col: 2, .. }
        ));
        assert!(matches!(
            bad(vec![0, 2, 3, 4], vec![0, 2, 1, 0, 2]),
            NewtonError::InvalidPattern { .. }
        ));
        assert!(matches!(
            bad(vec![0, 2, 3, 5], vec![0, 3, 1, 0, 2]),
            NewtonError::IndexOutOfRange {
                row: 3,
                col: 0,
                dim: 3
            }
        ));
        assert!(matches!(
            bad(vec![0, 2, 5], vec![0, 2, 1, 0, 2]),
            NewtonError::DimensionMismatch { .. }
        ));
    }

    #[test]
    fn asymmetry_found_by_the_transpose_matches_the_first_missing_mirror() {
        // (2, 0) has no mirror (0, 2); (1, 1) and the diagonal are fine.
        let p = SparsePattern::from_entries(3, &[(0, 0), (2, 0), (1, 1), (2, 2)]).unwrap();
        assert_eq!(p.first_asymmetric_entry(), Some((2, 0)));
        // Same column counts as its transpose, different rows: (1, 0) and (0, 2).
        let q = SparsePattern::from_entries(3, &[(1, 0), (0, 2), (2, 1)]).unwrap();
        assert_eq!(q.first_asymmetric_entry(), Some((1, 0)));
    }

    #[test]
    fn out_of_range_and_empty() {
        assert_eq!(
            SparsePattern::from_entries(2, &[(0, 2)]),
            Err(NewtonError::IndexOutOfRange {
                row: 0,
                col: 2,
                dim: 2
            })
        );
        assert_eq!(
            SparsePattern::from_entries(0, &[]),
            Err(NewtonError::EmptyPattern)
        );
        assert_eq!(
            SparsePattern::from_entries(3, &[]),
            Err(NewtonError::EmptyPattern)
        );
    }

    #[test]
    fn mul_vec_matches_dense() {
        let p = SparsePattern::from_entries(2, &[(0, 0), (0, 1), (1, 1)]).unwrap();
        let mut y = [9.0; 2];
        // values: (0,0)=1, (0,1)=2, (1,1)=3
        p.mul_vec(&[1.0, 2.0, 3.0], &[1.0, -1.0], &mut y);
        assert_eq!(y, [-1.0, -3.0]);
    }
}
