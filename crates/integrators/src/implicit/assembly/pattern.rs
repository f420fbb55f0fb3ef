//! Discovery of the block pattern: the blocks and pairs the forces report, bucketed by block
//! column, and the slot of each block in the entry pattern.
use super::NO_SLOT;
use timestep_model::{JacobianSink, Matrix3, Wrt};
use timestep_newton::{NewtonError, SparsePattern};

/// Records the sequences of blocks and of pairs the forces report.
#[derive(Default)]
pub(super) struct Recorder {
    pub blocks: Vec<(Wrt, usize, usize)>,
    pub pairs: Vec<(Wrt, usize, usize)>,
}

impl JacobianSink for Recorder {
    fn add_block(&mut self, wrt: Wrt, i: usize, j: usize, _block: &Matrix3<f64>) {
        self.blocks.push((wrt, i, j));
    }

    fn add_pair(&mut self, wrt: Wrt, i: usize, j: usize, _block: &Matrix3<f64>) {
        if i == j {
            // Degenerate: four blocks on one diagonal block (the sink does the same).
            self.blocks.extend([(wrt, i, i); 4]);
        } else {
            self.pairs.push((wrt, i, j));
        }
    }
}

/// The free indices of the particles: `free_of[p]` (`NO_SLOT` when pinned), and the particle
/// of each free index.
pub(super) fn free_indices(pinned: impl Fn(usize) -> bool, n: usize) -> (Vec<u32>, Vec<usize>) {
    let mut free_of = vec![NO_SLOT; n];
    let mut free_particles = Vec::new();
    for (i, slot) in free_of.iter_mut().enumerate() {
        if !pinned(i) {
            *slot = free_particles.len() as u32;
            free_particles.push(i);
        }
    }
    (free_of, free_particles)
}

/// The block pattern on the free particles, column by column: sorted block rows per block
/// column (compressed, as a CSC of 3x3 blocks).
pub(super) struct BlockColumns {
    /// Block column `b` holds rows `rows[ptr[b]..ptr[b + 1]]`.
    ptr: Vec<usize>,
    rows: Vec<u32>,
}

impl BlockColumns {
    /// Every free pair a force reports (`pairs`, free indices), both ways, plus the diagonal,
    /// over `nf` free particles; bucketed by block column (counting sort), then each short
    /// column sorted and deduplicated. O(blocks reported), no global sort (docs/benchmarks.md).
    pub fn from_pairs<I: Iterator<Item = (u32, u32)>>(nf: usize, pairs: impl Fn() -> I) -> Self {
        let mut ptr = vec![0usize; nf + 1];
        for f in 0..nf {
            ptr[f + 1] = 1;
        }
        for (fi, fj) in pairs() {
            ptr[fj as usize + 1] += 1;
            ptr[fi as usize + 1] += 1;
        }
        for f in 0..nf {
            ptr[f + 1] += ptr[f];
        }
        let mut next = ptr[..nf].to_vec();
        let mut rows = vec![0u32; ptr[nf]];
        let mut push = |col: u32, row: u32| {
            rows[next[col as usize]] = row;
            next[col as usize] += 1;
        };
        for f in 0..nf as u32 {
            push(f, f);
        }
        for (fi, fj) in pairs() {
            push(fj, fi);
            push(fi, fj);
        }
        let mut columns = Self { ptr, rows };
        columns.sort_and_deduplicate();
        columns
    }

    /// Sort and deduplicate each block column in place, compacting the columns.
    fn sort_and_deduplicate(&mut self) {
        let nf = self.ptr.len() - 1;
        let (ptr, rows) = (&mut self.ptr, &mut self.rows);
        let mut write = 0usize;
        let mut col_start = 0usize;
        for f in 0..nf {
            let (lo, hi) = (col_start, ptr[f + 1]);
            col_start = hi;
            rows[lo..hi].sort_unstable();
            let begin = write;
            for k in lo..hi {
                if k == lo || rows[k] != rows[k - 1] {
                    rows[write] = rows[k];
                    write += 1;
                }
            }
            ptr[f] = begin;
        }
        ptr[nf] = write;
        rows.truncate(write);
    }

    /// The rows of block column `b`.
    fn column(&self, b: usize) -> &[u32] {
        &self.rows[self.ptr[b]..self.ptr[b + 1]]
    }

    /// The entry pattern: block column `b` holds, in each of its 3 columns, rows 3a..3a+3 for
    /// each block row a.
    pub fn entry_pattern(&self) -> Result<SparsePattern, NewtonError> {
        let nf = self.ptr.len() - 1;
        let dim = 3 * nf;
        let mut col_ptr = vec![0usize; dim + 1];
        let mut row_idx = Vec::with_capacity(9 * self.rows.len());
        for b in 0..nf {
            let rows = self.column(b);
            for c in 0..3 {
                for &a in rows {
                    let r = 3 * a as usize;
                    row_idx.extend_from_slice(&[r, r + 1, r + 2]);
                }
                col_ptr[3 * b + c + 1] = row_idx.len();
            }
        }
        SparsePattern::from_csc(dim, col_ptr, row_idx)
    }

    /// Slots of entries (3a, 3b + c), c = 0..3, in `pattern` (the entry pattern of these
    /// columns): column start + 3 x the position of a in block column b; `NO_SLOT` when either
    /// is pinned.
    pub fn slots(&self, pattern: &SparsePattern, a: u32, b: u32) -> [u32; 3] {
        if a == NO_SLOT || b == NO_SLOT {
            return [NO_SLOT; 3];
        }
        let k = self
            .column(b as usize)
            .binary_search(&a)
            .expect("block is in the pattern");
        std::array::from_fn(|c| {
            let s = pattern.col_ptr()[3 * b as usize + c] + 3 * k;
            debug_assert_eq!(pattern.slot(3 * a as usize, 3 * b as usize + c), Some(s));
            s as u32
        })
    }
}
