//! Fill-reducing orderings for the Cholesky symbolic analysis: faer's AMD, a caller's
//! permutation, or a geometric nested dissection of coordinates given per unknown.
//!
//! Nested dissection (George 1973): split the unknowns at the median of the coordinate with the
//! largest extent, take as separator the unknowns of the lower half that have a matrix entry
//! in the upper half (so the separator is as wide as the longest coupling reaches, whatever the
//! spring lengths), order both halves recursively and the separator last. Parts of at most
//! [`ND_LEAF`] unknowns keep their input order.

use crate::NewtonError;

/// Parts of at most this many unknowns are not split further.
pub const ND_LEAF: usize = 48;

/// Which fill-reducing ordering the Cholesky symbolic analysis uses.
#[derive(Debug, Clone, PartialEq)]
pub enum Ordering {
    /// faer's approximate minimum degree (the default).
    Amd,
    /// A permutation given by the caller: `perm[k]` is the unknown eliminated `k`-th.
    Custom(Vec<usize>),
    /// Geometric nested dissection of one point per unknown (`coords[i]` for unknown `i`,
    /// e.g. the rest position of its particle), computed by [`nested_dissection`].
    NestedDissection(Vec<[f64; 3]>),
}

/// A permutation `perm` (`perm[k]` eliminated `k`-th) and its inverse.
pub(super) type PermPair = (Vec<usize>, Vec<usize>);

/// The permutation and its inverse for `ordering` on the `n x n` pattern `(col_ptr, row_idx)`
/// (`None` for AMD, which faer computes itself).
///
/// Errors: [`NewtonError::DimensionMismatch`] for a permutation or coordinate list of the wrong
/// length, [`NewtonError::InvalidOrdering`] for a list that is not a permutation or a
/// non-finite coordinate.
pub(super) fn permutation(
    ordering: &Ordering,
    n: usize,
    col_ptr: &[usize],
    row_idx: &[usize],
) -> Result<Option<PermPair>, NewtonError> {
    let perm = match ordering {
        Ordering::Amd => return Ok(None),
        Ordering::Custom(perm) => {
            if perm.len() != n {
                return Err(NewtonError::DimensionMismatch {
                    what: "custom ordering (one entry per unknown)",
                    expected: n,
                    found: perm.len(),
                });
            }
            perm.clone()
        }
        Ordering::NestedDissection(coords) => {
            if coords.len() != n {
                return Err(NewtonError::DimensionMismatch {
                    what: "nested-dissection coordinates (one point per unknown)",
                    expected: n,
                    found: coords.len(),
                });
            }
            if let Some(index) = coords.iter().position(|c| c.iter().any(|v| !v.is_finite())) {
                return Err(NewtonError::InvalidOrdering {
                    index,
                    detail: "non-finite coordinate",
                });
            }
            nested_dissection(coords, col_ptr, row_idx)
        }
    };
    let mut inv = vec![usize::MAX; n];
    for (k, &i) in perm.iter().enumerate() {
        if i >= n || inv[i] != usize::MAX {
            return Err(NewtonError::InvalidOrdering {
                index: k,
                detail: "entry out of range or repeated: not a permutation",
            });
        }
        inv[i] = k;
    }
    Ok(Some((perm, inv)))
}

/// Geometric nested dissection (see the module docs): returns `perm` with `perm[k]` the
/// unknown eliminated `k`-th. Deterministic: ties in the median split are broken by index.
pub fn nested_dissection(coords: &[[f64; 3]], col_ptr: &[usize], row_idx: &[usize]) -> Vec<usize> {
    let n = coords.len();
    let mut perm = Vec::with_capacity(n);
    // Which part each unknown is in while its part is being split (0 lower, 1 upper).
    let mut side = vec![0u8; n];
    let mut in_part = vec![false; n];
    let all: Vec<usize> = (0..n).collect();
    dissect(
        all,
        coords,
        col_ptr,
        row_idx,
        &mut side,
        &mut in_part,
        &mut perm,
    );
    perm
}

fn dissect(
    mut part: Vec<usize>,
    coords: &[[f64; 3]],
    col_ptr: &[usize],
    row_idx: &[usize],
    side: &mut [u8],
    in_part: &mut [bool],
    perm: &mut Vec<usize>,
) {
    if part.len() <= ND_LEAF {
        perm.extend_from_slice(&part);
        return;
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &i in &part {
        for d in 0..3 {
            lo[d] = lo[d].min(coords[i][d]);
            hi[d] = hi[d].max(coords[i][d]);
        }
    }
    let axis = (0..3)
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
        .unwrap_or(0);
    part.sort_by(|&a, &b| coords[a][axis].total_cmp(&coords[b][axis]).then(a.cmp(&b)));
    let half = part.len() / 2;
    // Unknowns at the median coordinate all go to one side, so a grid line is never cut.
    let median = coords[part[half]][axis];
    let cut = part.partition_point(|&i| coords[i][axis] < median);
    let cut = if cut == 0 {
        part.partition_point(|&i| coords[i][axis] <= median)
    } else {
        cut
    };
    if cut == 0 || cut == part.len() {
        perm.extend_from_slice(&part);
        return;
    }
    for (k, &i) in part.iter().enumerate() {
        side[i] = u8::from(k >= cut);
        in_part[i] = true;
    }
    let (mut lower, mut upper, mut separator) = (Vec::new(), Vec::new(), Vec::new());
    for &i in &part[..cut] {
        let couples_upper = row_idx[col_ptr[i]..col_ptr[i + 1]]
            .iter()
            .any(|&r| in_part[r] && side[r] == 1);
        if couples_upper {
            separator.push(i);
        } else {
            lower.push(i);
        }
    }
    upper.extend_from_slice(&part[cut..]);
    for &i in &part {
        in_part[i] = false;
    }
    dissect(lower, coords, col_ptr, row_idx, side, in_part, perm);
    dissect(upper, coords, col_ptr, row_idx, side, in_part, perm);
    perm.extend_from_slice(&separator);
}
