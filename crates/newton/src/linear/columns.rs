//! Several right-hand sides with one factorization: `reserve_columns`, one-column bits
//! (`solve_columns_in_place`) or faer's blocked kernels (`solve_block_in_place`).
use super::{check_solution, FactorizationKind, LinearSolver};
use crate::NewtonError;

impl LinearSolver {
    /// Grows the scratch memory, once, so that [`solve_columns_in_place`](Self::solve_columns_in_place)
    /// with up to `ncols` right-hand sides does not allocate (call it at set-up).
    pub fn reserve_columns(&mut self, ncols: usize) {
        if ncols <= self.rhs_columns {
            return;
        }
        self.rhs_columns = ncols;
        if let Some(c) = &self.cholesky {
            self.scratch.grow(c.scratch(self.par, ncols));
        }
        if let Some(lu) = &self.lu {
            self.scratch.grow(lu.scratch(ncols));
        }
    }

    /// Solves `A X = rhs` in place for `ncols` right-hand sides at once (`rhs` column-major,
    /// `n x ncols`) with the factorization of the last [`factorize`](Self::factorize): each
    /// column gets the bits [`solve_in_place`](Self::solve_in_place) would give it, and each
    /// counts as one solve in [`LinearSolverStats::solves`](crate::LinearSolverStats::solves). Simplicial `f64` factors solve all
    /// columns in one pass; supernodal ones column by column (faer's blocked multi-column solve
    /// changes the last bits), and an `f32` factor (mixed precision) refines column by column. Does not
    /// allocate after [`reserve_columns(ncols)`](Self::reserve_columns) (without it, the first
    /// call grows the scratch memory).
    ///
    /// Errors: as `solve_in_place`, with [`NewtonError::DimensionMismatch`] when
    /// `rhs.len() != n * ncols`.
    pub fn solve_columns_in_place(
        &mut self,
        rhs: &mut [f64],
        ncols: usize,
    ) -> Result<(), NewtonError> {
        let n = self.pattern.n;
        if Some(rhs.len()) != n.checked_mul(ncols) {
            return Err(NewtonError::DimensionMismatch {
                what: "right-hand sides (n x ncols)",
                expected: n.saturating_mul(ncols),
                found: rhs.len(),
            });
        }
        let kind = self.last.ok_or(NewtonError::NotFactorized)?;
        if ncols == 0 {
            return Ok(());
        }
        self.reserve_columns(ncols);
        if self.mixed_active {
            for column in rhs.chunks_exact_mut(n) {
                if self.mixed_active {
                    self.solve_mixed(column)?;
                } else {
                    let kind = self.last.ok_or(NewtonError::NotFactorized)?;
                    self.solve_direct(kind, column, 1);
                }
            }
        } else {
            self.solve_direct(kind, rhs, ncols);
        }
        check_solution(rhs, n)?;
        self.stats.solves += ncols;
        Ok(())
    }

    /// [`solve_columns_in_place`](Self::solve_columns_in_place) with an `f64` Cholesky factor
    /// (`LL^T`, `LDL^T`) solving every column in one call of faer's blocked kernels, also on a
    /// supernodal factor: about a quarter faster for three columns, each column's last bits
    /// other than a one-column solve's (the same for the same input). Other factors (LU, an
    /// `f32` factor) solve as `solve_columns_in_place`.
    pub fn solve_block_in_place(
        &mut self,
        rhs: &mut [f64],
        ncols: usize,
    ) -> Result<(), NewtonError> {
        let kind = self.last.ok_or(NewtonError::NotFactorized)?;
        let cholesky = matches!(kind, FactorizationKind::Llt | FactorizationKind::Ldlt);
        let n = self.pattern.n;
        if !cholesky || self.mixed_active || ncols == 0 || Some(rhs.len()) != n.checked_mul(ncols) {
            return self.solve_columns_in_place(rhs, ncols);
        }
        self.reserve_columns(ncols);
        let factor = self.cholesky.as_ref().expect("Cholesky state");
        let ldlt = kind == FactorizationKind::Ldlt;
        factor.solve_maybe_blocked(ldlt, rhs, ncols, &mut self.scratch.mem, true);
        check_solution(rhs, n)?;
        self.stats.solves += ncols;
        Ok(())
    }
}
