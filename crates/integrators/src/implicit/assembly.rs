//! Assembly of `M - alpha dF/dv - beta dF/dx` on the free degrees of freedom, into the slots of
//! a fixed sparse pattern (docs/methods.md, "The implicit methods"; the pair path:
//! docs/history/benchmarks-2026-12.md, "Pairs written in one pass").
mod pattern;
mod sink;

use pattern::{free_indices, BlockColumns, Recorder};
use sink::{AssemblySink, BlockSide, Emission, PairEmission};
use timestep_model::System;
use timestep_newton::{NewtonError, SparsePattern};

/// The slot of an entry whose particle is pinned (no unknown).
const NO_SLOT: u32 = u32::MAX;

/// Assembles the implicit-step matrix `M - alpha dF/dv - beta dF/dx` on the free degrees of
/// freedom: maps particles to unknowns and force blocks to matrix slots, built once per system.
///
/// ```
/// use timestep_integrators::{TangentAssembler, TangentMode};
/// use timestep_model::{Particles, Spring, SpringForce, System};
/// let mut system = System::new(Particles::new(vec![1.0, 2.0], &[0]).unwrap());
/// system.add_force(SpringForce::new(vec![Spring::new(0, 1, 10.0, 0.0)])).unwrap();
/// let asm = TangentAssembler::new(&system, TangentMode::Exact).unwrap();
/// assert_eq!(asm.dim(), 3); // the pinned particle is eliminated
/// let mut values = vec![0.0; asm.pattern().nnz()];
/// let (x, v) = ([0.0; 6], [0.0; 6]);
/// asm.assemble(&system, &x, &v, 0.0, 0.1, 0.01, &mut values, None);
/// // Diagonal: m + dt^2 k = 2 + 0.01 * 10.
/// assert!((values[asm.pattern().slot(0, 0).unwrap()] - 2.1).abs() < 1e-15);
/// ```
#[derive(Debug, Clone)]
pub struct TangentAssembler {
    pattern: SparsePattern,
    /// Free index of each particle, `NO_SLOT` when pinned.
    free_of: Vec<u32>,
    /// Particle of each free index.
    pub(crate) free_particles: Vec<usize>,
    /// Diagonal slot of each free unknown.
    diag_slots: Vec<u32>,
    /// Per column `(start, end)` slots; the lower triangle of column `j` is `diag_slots[j]..end`.
    lower_ranges: Vec<(u32, u32)>,
    /// Mass of each free unknown (kg).
    pub(crate) mass: Vec<f64>,
    emissions: Vec<Emission>,
    /// The pairs reported through `add_pair`, in their order (a sequence apart from the blocks).
    pair_emissions: Vec<PairEmission>,
    /// Which tangent to assemble.
    mode: TangentMode,
}

/// Which Jacobian the implicit methods assemble (docs/methods.md, "The implicit methods").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TangentMode {
    /// The exact `dF/dx`, `dF/dv`: Newton converges quadratically; LU when a force's tangent
    /// is asymmetric (spring damping).
    Exact,
    /// The symmetric part of the exact tangent: Cholesky; indefinite under compression.
    Symmetric,
    /// Each force's negative-semidefinite approximation ([`timestep_model::Force::add_definite_jacobian`]),
    /// symmetrized: the matrix is positive definite, Cholesky always applies and every Newton
    /// step descends the incremental potential.
    Definite,
}

impl TangentMode {
    /// True when the assembled matrix is the symmetric part of what the forces report.
    fn symmetrizes(self) -> bool {
        self != TangentMode::Exact
    }
}

impl TangentAssembler {
    /// Set up for `system` with the tangent `mode`: discovers the block pattern (the same
    /// for every state, by the `Force` contract).
    pub fn new(system: &System, mode: TangentMode) -> Result<Self, NewtonError> {
        let particles = system.particles();
        let (free_of, free_particles) = free_indices(|i| particles.is_pinned(i), particles.len());
        let mass: Vec<f64> = free_particles
            .iter()
            .flat_map(|&p| [particles.masses()[p]; 3])
            .collect();
        let zeros = vec![0.0; system.dof()];
        let mut recorder = Recorder::default();
        system.jacobian_at(&zeros, &zeros, 0.0, &mut recorder);

        let dim = 3 * free_particles.len();
        let columns = BlockColumns::from_pairs(free_particles.len(), || {
            recorder
                .blocks
                .iter()
                .chain(&recorder.pairs)
                .filter_map(|&(_, i, j)| {
                    let (fi, fj) = (free_of[i], free_of[j]);
                    (fi != NO_SLOT && fj != NO_SLOT).then_some((fi, fj))
                })
        });
        let pattern = columns.entry_pattern()?;
        let block_slots = |a: u32, b: u32| columns.slots(&pattern, a, b);
        let pair_emissions = recorder
            .pairs
            .iter()
            .map(|&(wrt, i, j)| {
                let (fi, fj) = (free_of[i], free_of[j]);
                let (a, b) = (fi.max(fj), fi.min(fj));
                PairEmission {
                    wrt,
                    i: i as u32,
                    j: j as u32,
                    fi,
                    fj,
                    lower: block_slots(a, b),
                    upper: block_slots(b, a),
                }
            })
            .collect();
        let emissions = recorder
            .blocks
            .iter()
            .map(|&(wrt, i, j)| Emission {
                wrt,
                i: i as u32,
                j: j as u32,
                slots: block_slots(free_of[i], free_of[j]),
                slots_t: block_slots(free_of[j], free_of[i]),
                side: BlockSide::of(free_of[i], free_of[j]),
            })
            .collect();
        let diag_slots = (0..dim)
            .map(|d| pattern.slot(d, d).expect("diagonal is in the pattern") as u32)
            .collect();
        let lower_ranges = (0..dim)
            .map(|j| (pattern.col_ptr()[j] as u32, pattern.col_ptr()[j + 1] as u32))
            .collect();
        Ok(Self {
            lower_ranges,
            pattern,
            free_of,
            free_particles,
            diag_slots,
            mass,
            emissions,
            pair_emissions,
            mode,
        })
    }

    /// The tangent this assembler builds.
    pub fn mode(&self) -> TangentMode {
        self.mode
    }

    /// The sparsity pattern on the free unknowns.
    pub fn pattern(&self) -> &SparsePattern {
        &self.pattern
    }

    /// Number of free unknowns (3 per free particle).
    pub fn dim(&self) -> usize {
        self.mass.len()
    }

    /// Write `M - alpha dF/dv - beta dF/dx` at `(x, v, t)` into `values` (zeroed first).
    /// With `kv = Some((v, out))` also accumulates the exact `dF/dx v` into `out` (full `3n`).
    /// A force that reports a block outside the pattern breaks the `Force` contract: the
    /// values are then poisoned with NaN so the solver reports a non-finite Jacobian.
    #[allow(clippy::too_many_arguments)]
    pub fn assemble(
        &self,
        system: &System,
        x: &[f64],
        v: &[f64],
        t: f64,
        alpha: f64,
        beta: f64,
        values: &mut [f64],
        kv: Option<(&[f64], &mut [f64])>,
    ) {
        self.assemble_into(system, (x, v, t), alpha, beta, values, kv, false);
    }

    /// As [`assemble`](Self::assemble), but writes only the **lower triangle** (`row >= col`)
    /// of a symmetric matrix, which is all that `LinearSolver` reads for
    /// `MatrixKind::SymmetricPositiveDefinite`; the upper slots are left as they were. Each
    /// block reported at `(i, j)` goes once into the lower block: `B/2` below the diagonal,
    /// `B^T/2` from above it (the symmetrized tangents), or `B` itself for the exact tangent of
    /// a symmetric system (blocks above the diagonal are then skipped).
    ///
    /// Only for a symmetric result: the symmetrizing modes, or `Exact` when
    /// `System::jacobian_is_symmetric` holds.
    #[allow(clippy::too_many_arguments)]
    pub fn assemble_lower(
        &self,
        system: &System,
        x: &[f64],
        v: &[f64],
        t: f64,
        alpha: f64,
        beta: f64,
        values: &mut [f64],
        kv: Option<(&[f64], &mut [f64])>,
    ) {
        self.assemble_into(system, (x, v, t), alpha, beta, values, kv, true);
    }

    #[allow(clippy::too_many_arguments)]
    fn assemble_into(
        &self,
        system: &System,
        (x, v, t): (&[f64], &[f64], f64),
        alpha: f64,
        beta: f64,
        values: &mut [f64],
        kv: Option<(&[f64], &mut [f64])>,
        lower_only: bool,
    ) {
        if lower_only {
            for (range, &d) in self.lower_ranges.iter().zip(&self.diag_slots) {
                values[d as usize..range.1 as usize].fill(0.0);
            }
        } else {
            values.fill(0.0);
        }
        for (d, &s) in self.diag_slots.iter().enumerate() {
            values[s as usize] = self.mass[d];
        }
        let mut sink = AssemblySink {
            asm: self,
            values,
            coef_x: -beta,
            coef_v: -alpha,
            next: 0,
            next_pair: 0,
            outside_pattern: false,
            kv,
            lower_only,
        };
        if self.mode == TangentMode::Definite {
            system.definite_jacobian_at(x, v, t, &mut sink);
        } else {
            system.jacobian_at(x, v, t, &mut sink);
        }
        if sink.outside_pattern {
            values.fill(f64::NAN);
        }
    }

    /// Gather the free entries of a full `3n` array into `out` (3 per free particle).
    pub fn gather(&self, full: &[f64], out: &mut [f64]) {
        for (f, &p) in self.free_particles.iter().enumerate() {
            out[3 * f..3 * f + 3].copy_from_slice(&full[3 * p..3 * p + 3]);
        }
    }

    /// Scatter free entries into a full `3n` array (pinned entries untouched).
    pub fn scatter(&self, free: &[f64], full: &mut [f64]) {
        for (f, &p) in self.free_particles.iter().enumerate() {
            full[3 * p..3 * p + 3].copy_from_slice(&free[3 * f..3 * f + 3]);
        }
    }

    fn lookup(&self, i: usize, j: usize) -> Option<[u32; 3]> {
        let (fi, fj) = (self.free_of[i], self.free_of[j]);
        if fi == NO_SLOT || fj == NO_SLOT {
            return Some([NO_SLOT; 3]);
        }
        let mut out = [0; 3];
        for (c, o) in out.iter_mut().enumerate() {
            *o = self.pattern.slot(3 * fi as usize, 3 * fj as usize + c)? as u32;
        }
        Some(out)
    }
}
