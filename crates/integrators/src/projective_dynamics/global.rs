//! The global step of projective dynamics: `(M/h^2 + drag/h + L_w) X = b` over the free
//! particles, `L_w` the springs' weighted graph Laplacian (weights `k + c/h`), one matrix for
//! x, y and z, factored once per step length.
use timestep_model::DampedSpring;
use timestep_newton::{LinearSolver, MatrixKind, NewtonError, SparsePattern};

/// Marks a pinned particle in `free_index`.
pub(crate) const PINNED: usize = timestep_kernels::PINNED;

/// The factorization of the global matrix (apart from the layout, so a solve and a read of
/// the layout can be borrowed together).
pub(crate) struct GlobalFactor {
    solver: LinearSolver,
}

impl GlobalFactor {
    /// `rhs <- A^-1 rhs` for the three columns x, y, z (`rhs` column-major, `3 nf`), in one
    /// blocked solve.
    pub fn solve(&mut self, rhs: &mut [f64]) -> Result<(), NewtonError> {
        self.solver.solve_block_in_place(rhs, 3)
    }
}

/// The global matrix and its factorization.
pub(crate) struct GlobalMatrix {
    /// Free particles.
    pub nf: usize,
    /// Row of each particle, or [`PINNED`].
    pub free_index: Vec<usize>,
    /// Diagonal slot of each row.
    diag_slot: Vec<usize>,
    /// Slots `(i, j)` and `(j, i)` of each spring with both ends free.
    pair_slots: Vec<Option<(usize, usize)>>,
    values: Vec<f64>,
    /// The factorization and its solves.
    pub factor: GlobalFactor,
    /// Bits of the step length the factorization is for.
    factored_for: Option<u64>,
    /// Numeric factorizations so far.
    pub factorizations: u64,
}

impl GlobalMatrix {
    /// The pattern of the free particles and `springs` (symbolic analysis now).
    pub fn new(inverse_masses: &[f64], springs: &[DampedSpring]) -> Result<Self, NewtonError> {
        let mut free_index = vec![PINNED; inverse_masses.len()];
        let mut nf = 0;
        for (p, &w) in inverse_masses.iter().enumerate() {
            if w > 0.0 {
                free_index[p] = nf;
                nf += 1;
            }
        }
        let mut entries: Vec<(usize, usize)> = (0..nf).map(|r| (r, r)).collect();
        for s in springs {
            let (a, b) = (free_index[s.spring.i], free_index[s.spring.j]);
            if a != PINNED && b != PINNED && a != b {
                entries.push((a, b));
                entries.push((b, a));
            }
        }
        let pattern = SparsePattern::from_entries(nf, &entries)?;
        let slot = |r: usize, c: usize| pattern.slot(r, c).expect("entry of the pattern");
        let diag_slot = (0..nf).map(|r| slot(r, r)).collect();
        let pair_slots = springs
            .iter()
            .map(|s| {
                let (a, b) = (free_index[s.spring.i], free_index[s.spring.j]);
                (a != PINNED && b != PINNED && a != b).then(|| (slot(a, b), slot(b, a)))
            })
            .collect();
        let mut solver = LinearSolver::new(&pattern, MatrixKind::SymmetricPositiveDefinite)?;
        solver.reserve_columns(3);
        Ok(Self {
            nf,
            free_index,
            diag_slot,
            pair_slots,
            values: vec![0.0; pattern.nnz()],
            factor: GlobalFactor { solver },
            factored_for: None,
            factorizations: 0,
        })
    }

    /// Assemble and factor the matrix for step `h` unless it already is (`masses` of every
    /// particle, `drag` in kg/s).
    pub fn factor_for(
        &mut self,
        h: f64,
        masses: &[f64],
        drag: f64,
        springs: &[DampedSpring],
    ) -> Result<(), NewtonError> {
        if self.factored_for == Some(h.to_bits()) {
            return Ok(());
        }
        self.factored_for = None;
        self.values.fill(0.0);
        let inv_h2 = 1.0 / (h * h);
        for (p, &row) in self.free_index.iter().enumerate() {
            if row != PINNED {
                self.values[self.diag_slot[row]] += masses[p] * inv_h2 + drag / h;
            }
        }
        for (s, slots) in springs.iter().zip(&self.pair_slots) {
            let w = s.spring.k + s.c / h;
            for end in [s.spring.i, s.spring.j] {
                let row = self.free_index[end];
                if row != PINNED {
                    self.values[self.diag_slot[row]] += w;
                }
            }
            if let Some((ij, ji)) = *slots {
                self.values[ij] -= w;
                self.values[ji] -= w;
            }
        }
        self.factor.solver.factorize(&self.values)?;
        self.factorizations += 1;
        self.factored_for = Some(h.to_bits());
        Ok(())
    }
}
