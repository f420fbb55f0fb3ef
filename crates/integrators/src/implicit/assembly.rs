//! Assembly of `M - alpha dF/dv - beta dF/dx` on the free degrees of freedom, into the slots of
//! a fixed sparse pattern (docs/methods.md, "The implicit methods"; the pair path: docs/benchmarks.md, "Pairs written in one pass").
use timestep_model::{JacobianSink, Matrix3, System, Wrt};
use timestep_newton::{NewtonError, SparsePattern};

const NO_SLOT: u32 = u32::MAX;

/// One block the forces report, and where its three columns start in the values array.
#[derive(Debug, Clone, Copy)]
struct Emission {
    wrt: Wrt,
    i: u32,
    j: u32,
    /// Slot of entry (3 fi, 3 fj + c) for c = 0..3; rows 3 fi + 1, + 2 follow it.
    slots: [u32; 3],
    /// Slots of the transposed block (j, i), used when symmetrizing.
    slots_t: [u32; 3],
    /// Where block (i, j) lies: below, on or above the block diagonal.
    side: BlockSide,
}

/// One pair a force reports through [`JacobianSink::add_pair`] (`+B` at ii and jj, `-B` at
/// ij and ji), with the slots its off-diagonal blocks go to.
#[derive(Debug, Clone, Copy)]
struct PairEmission {
    wrt: Wrt,
    i: u32,
    j: u32,
    /// Free indices of `i` and `j`, `NO_SLOT` when pinned.
    fi: u32,
    fj: u32,
    /// Slots of the off-diagonal block below the block diagonal, `(max(fi, fj), min(fi, fj))`,
    /// per column as in [`Emission::slots`]; `NO_SLOT` when either end is pinned.
    lower: [u32; 3],
    /// Slots of the block above it, `(min, max)`.
    upper: [u32; 3],
}

/// Position of a 3x3 block `(fi, fj)` of free unknowns relative to the block diagonal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BlockSide {
    Lower,
    Diagonal,
    Upper,
}

impl BlockSide {
    fn of(fi: u32, fj: u32) -> Self {
        match fi.cmp(&fj) {
            std::cmp::Ordering::Greater => BlockSide::Lower,
            std::cmp::Ordering::Equal => BlockSide::Diagonal,
            std::cmp::Ordering::Less => BlockSide::Upper,
        }
    }
}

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

/// Records the sequences of blocks and of pairs the forces report.
#[derive(Default)]
struct Recorder {
    blocks: Vec<(Wrt, usize, usize)>,
    pairs: Vec<(Wrt, usize, usize)>,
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

impl TangentAssembler {
    /// Set up for `system` with the tangent `mode`: discovers the block pattern (the same
    /// for every state, by the `Force` contract).
    pub fn new(system: &System, mode: TangentMode) -> Result<Self, NewtonError> {
        let particles = system.particles();
        let n = particles.len();
        let mut free_of = vec![NO_SLOT; n];
        let mut free_particles = Vec::new();
        for (i, slot) in free_of.iter_mut().enumerate() {
            if !particles.is_pinned(i) {
                *slot = free_particles.len() as u32;
                free_particles.push(i);
            }
        }
        let mass: Vec<f64> = free_particles
            .iter()
            .flat_map(|&p| [particles.masses()[p]; 3])
            .collect();
        let zeros = vec![0.0; system.dof()];
        let mut recorder = Recorder::default();
        system.jacobian_at(&zeros, &zeros, 0.0, &mut recorder);

        let dim = 3 * free_particles.len();
        let nf = free_particles.len();
        // Block pattern, column by column: every free pair a force reports, both ways, plus
        // the diagonal; bucketed by block column (counting sort), then each short column
        // sorted and deduplicated. O(blocks reported), no global sort (docs/benchmarks.md).
        let pairs = || {
            recorder
                .blocks
                .iter()
                .chain(&recorder.pairs)
                .filter_map(|&(_, i, j)| {
                    let (fi, fj) = (free_of[i], free_of[j]);
                    (fi != NO_SLOT && fj != NO_SLOT).then_some((fi, fj))
                })
        };
        let mut block_ptr = vec![0usize; nf + 1];
        for f in 0..nf {
            block_ptr[f + 1] = 1;
        }
        for (fi, fj) in pairs() {
            block_ptr[fj as usize + 1] += 1;
            block_ptr[fi as usize + 1] += 1;
        }
        for f in 0..nf {
            block_ptr[f + 1] += block_ptr[f];
        }
        let mut next = block_ptr[..nf].to_vec();
        let mut block_rows = vec![0u32; block_ptr[nf]];
        let mut push = |col: u32, row: u32| {
            block_rows[next[col as usize]] = row;
            next[col as usize] += 1;
        };
        for f in 0..nf as u32 {
            push(f, f);
        }
        for (fi, fj) in pairs() {
            push(fj, fi);
            push(fi, fj);
        }
        // Sort and deduplicate each block column in place, compacting the columns.
        let mut write = 0usize;
        let mut col_start = 0usize;
        for f in 0..nf {
            let (lo, hi) = (col_start, block_ptr[f + 1]);
            col_start = hi;
            block_rows[lo..hi].sort_unstable();
            let begin = write;
            for k in lo..hi {
                if k == lo || block_rows[k] != block_rows[k - 1] {
                    block_rows[write] = block_rows[k];
                    write += 1;
                }
            }
            block_ptr[f] = begin;
        }
        block_ptr[nf] = write;
        block_rows.truncate(write);
        // Entries: block column b holds, in each of its 3 columns, rows 3a..3a+3 for each block row a.
        let mut col_ptr = vec![0usize; dim + 1];
        let mut row_idx = Vec::with_capacity(9 * write);
        for b in 0..nf {
            let rows = &block_rows[block_ptr[b]..block_ptr[b + 1]];
            for c in 0..3 {
                for &a in rows {
                    let r = 3 * a as usize;
                    row_idx.extend_from_slice(&[r, r + 1, r + 2]);
                }
                col_ptr[3 * b + c + 1] = row_idx.len();
            }
        }
        let pattern = SparsePattern::from_csc(dim, col_ptr, row_idx)?;
        // Slot of entry (3a, 3b + c): column start + 3 x the position of a in block column b.
        let block_slots = |a: u32, b: u32| -> [u32; 3] {
            if a == NO_SLOT || b == NO_SLOT {
                return [NO_SLOT; 3];
            }
            let rows = &block_rows[block_ptr[b as usize]..block_ptr[b as usize + 1]];
            let k = rows.binary_search(&a).expect("block is in the pattern");
            std::array::from_fn(|c| {
                let s = pattern.col_ptr()[3 * b as usize + c] + 3 * k;
                debug_assert_eq!(pattern.slot(3 * a as usize, 3 * b as usize + c), Some(s));
                s as u32
            })
        };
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

struct AssemblySink<'a> {
    asm: &'a TangentAssembler,
    values: &'a mut [f64],
    coef_x: f64,
    coef_v: f64,
    next: usize,
    next_pair: usize,
    outside_pattern: bool,
    kv: Option<(&'a [f64], &'a mut [f64])>,
    lower_only: bool,
}

impl AssemblySink<'_> {
    /// Lower triangle of a diagonal block: entry `(r, c)`, `r >= c`, gets
    /// `coef (B_rc + B_cr) / 2` when symmetrizing, `coef B_rc` otherwise.
    #[inline]
    fn write_diagonal_lower(&mut self, slots: [u32; 3], block: &Matrix3<f64>, coef: f64) {
        if slots[0] == NO_SLOT {
            return;
        }
        let sym = self.asm.mode.symmetrizes();
        for (c, &s) in slots.iter().enumerate() {
            let s = s as usize;
            for r in c..3 {
                let b = if sym {
                    0.5 * (block[(r, c)] + block[(c, r)])
                } else {
                    block[(r, c)]
                };
                self.values[s + r] += coef * b;
            }
        }
    }

    #[inline]
    fn write(&mut self, slots: [u32; 3], block: &Matrix3<f64>, coef: f64, transpose: bool) {
        if slots[0] == NO_SLOT {
            return;
        }
        for (c, &s) in slots.iter().enumerate() {
            let s = s as usize;
            for r in 0..3 {
                let b = if transpose {
                    block[(c, r)]
                } else {
                    block[(r, c)]
                };
                self.values[s + r] += coef * b;
            }
        }
    }
}

impl AssemblySink<'_> {
    /// Accumulate `block v_j` into `out_i` for a position block, when `K v` is asked for.
    #[inline]
    fn add_kv_block(&mut self, wrt: Wrt, i: usize, j: usize, block: &Matrix3<f64>) {
        if wrt == Wrt::Position {
            if let Some((v, out)) = self.kv.as_mut() {
                for r in 0..3 {
                    let mut acc = 0.0;
                    for c in 0..3 {
                        acc += block[(r, c)] * v[3 * j + c];
                    }
                    out[3 * i + r] += acc;
                }
            }
        }
    }

    fn coef(&self, wrt: Wrt) -> f64 {
        match wrt {
            Wrt::Position => self.coef_x,
            Wrt::Velocity => self.coef_v,
        }
    }

    /// One reported block into its slots (`slots_t`: the transposed block's).
    fn write_block(
        &mut self,
        wrt: Wrt,
        block: &Matrix3<f64>,
        slots: [u32; 3],
        slots_t: [u32; 3],
        side: BlockSide,
    ) {
        let coef = self.coef(wrt);
        if self.lower_only {
            let sym = self.asm.mode.symmetrizes();
            match side {
                BlockSide::Lower => {
                    self.write(slots, block, if sym { 0.5 * coef } else { coef }, false)
                }
                BlockSide::Upper if sym => self.write(slots_t, block, 0.5 * coef, true),
                BlockSide::Upper => {}
                BlockSide::Diagonal => self.write_diagonal_lower(slots, block, coef),
            }
        } else if self.asm.mode.symmetrizes() {
            // Symmetric part: B/2 at (i, j) and B^T/2 at (j, i).
            self.write(slots, block, 0.5 * coef, false);
            self.write(slots_t, block, 0.5 * coef, true);
        } else {
            self.write(slots, block, coef, false);
        }
    }

    /// A block off the recorded sequence: slots looked up in the pattern (binary searches);
    /// a block outside it poisons the values.
    fn add_block_looked_up(&mut self, wrt: Wrt, i: usize, j: usize, block: &Matrix3<f64>) {
        self.add_kv_block(wrt, i, j, block);
        match (self.asm.lookup(i, j), self.asm.lookup(j, i)) {
            (Some(a), Some(b)) => {
                let side = BlockSide::of(self.asm.free_of[i], self.asm.free_of[j]);
                self.write_block(wrt, block, a, b, side);
            }
            _ => self.outside_pattern = true,
        }
    }

    /// A recorded pair in one pass: with `M = coef B` (`coef (B + B^T)/2` when symmetrizing),
    /// `+M` into the diagonal blocks `(fi, fi)` and `(fj, fj)` and `-M` into the off-diagonal
    /// block(s), each entry written once (`A_ij = A_ji = -B`, so no transpose is needed); and
    /// `K v` as `B (v_i - v_j)` to `i`, its negative to `j`.
    #[inline]
    fn write_pair(&mut self, em: &PairEmission, block: &Matrix3<f64>) {
        if em.wrt == Wrt::Position {
            self.add_kv_pair(em, block);
        }
        let coef = self.coef(em.wrt);
        // Entry by entry: nalgebra's `&Matrix3 + Matrix3` was an out-of-line call here (14%
        // of the assembly in a profile).
        let m = if self.asm.mode.symmetrizes() {
            let h = 0.5 * coef;
            Matrix3::from_fn(|r, c| h * (block[(r, c)] + block[(c, r)]))
        } else {
            Matrix3::from_fn(|r, c| coef * block[(r, c)])
        };
        self.write_pair_matrix(em, &m);
    }

    /// A recorded position pair and the velocity pair after it (same particles) in one pass:
    /// `M = coef_x Bx + coef_v Bv` (its symmetric part when symmetrizing) written once.
    #[inline]
    fn write_damped_pair(&mut self, em: &PairEmission, bx: &Matrix3<f64>, bv: &Matrix3<f64>) {
        self.add_kv_pair(em, bx);
        let (cx, cv) = (self.coef_x, self.coef_v);
        let m = if self.asm.mode.symmetrizes() {
            let (hx, hv) = (0.5 * cx, 0.5 * cv);
            Matrix3::from_fn(|r, c| hx * (bx[(r, c)] + bx[(c, r)]) + hv * (bv[(r, c)] + bv[(c, r)]))
        } else {
            Matrix3::from_fn(|r, c| cx * bx[(r, c)] + cv * bv[(r, c)])
        };
        self.write_pair_matrix(em, &m);
    }

    /// `K v` of a position pair: `B (v_i - v_j)` to `i`, its negative to `j`, when asked for.
    #[inline]
    fn add_kv_pair(&mut self, em: &PairEmission, block: &Matrix3<f64>) {
        let (i, j) = (em.i as usize, em.j as usize);
        if let Some((v, out)) = self.kv.as_mut() {
            let dv = [
                v[3 * i] - v[3 * j],
                v[3 * i + 1] - v[3 * j + 1],
                v[3 * i + 2] - v[3 * j + 2],
            ];
            for r in 0..3 {
                let w = block[(r, 0)] * dv[0] + block[(r, 1)] * dv[1] + block[(r, 2)] * dv[2];
                out[3 * i + r] += w;
                out[3 * j + r] -= w;
            }
        }
    }

    /// `+m` into the diagonal blocks `(fi, fi)` and `(fj, fj)` and `-m` into the
    /// off-diagonal block(s) of a recorded pair, each entry written once.
    #[inline]
    fn write_pair_matrix(&mut self, em: &PairEmission, m: &Matrix3<f64>) {
        let first_row = |c: usize| if self.lower_only { c } else { 0 };
        for f in [em.fi, em.fj] {
            if f == NO_SLOT {
                continue;
            }
            let diag = &self.asm.diag_slots[3 * f as usize..3 * f as usize + 3];
            for (c, &d) in diag.iter().enumerate() {
                // Slot of the diagonal entry (3f + c, 3f + c); rows 3f.. lie at `d - c + r`.
                let r0 = first_row(c);
                let col = &mut self.values[d as usize + r0 - c..d as usize + 3 - c];
                for (r, e) in (r0..3).zip(col) {
                    *e += m[(r, c)];
                }
            }
        }
        if em.lower[0] == NO_SLOT {
            return;
        }
        let off: &[[u32; 3]] = if self.lower_only {
            std::slice::from_ref(&em.lower)
        } else {
            &[em.lower, em.upper]
        };
        for slots in off {
            for (c, &s) in slots.iter().enumerate() {
                let col = &mut self.values[s as usize..s as usize + 3];
                for (r, e) in col.iter_mut().enumerate() {
                    *e -= m[(r, c)];
                }
            }
        }
    }
}

impl JacobianSink for AssemblySink<'_> {
    fn add_zero_pair(&mut self, wrt: Wrt, i: usize, j: usize) {
        // Adds nothing: only the place in the sequence is taken (and checked).
        match self.asm.pair_emissions.get(self.next_pair) {
            Some(em) if i != j && em.wrt == wrt && em.i as usize == i && em.j as usize == j => {
                self.next_pair += 1;
            }
            _ => self.add_pair(wrt, i, j, &Matrix3::zeros()),
        }
    }

    fn add_block(&mut self, wrt: Wrt, i: usize, j: usize, block: &Matrix3<f64>) {
        let e = self.next;
        self.next += 1;
        match self.asm.emissions.get(e) {
            Some(em) if em.wrt == wrt && em.i as usize == i && em.j as usize == j => {
                let (slots, slots_t, side) = (em.slots, em.slots_t, em.side);
                self.add_kv_block(wrt, i, j, block);
                self.write_block(wrt, block, slots, slots_t, side);
            }
            _ => self.add_block_looked_up(wrt, i, j, block),
        }
    }

    fn add_damped_pair(
        &mut self,
        i: usize,
        j: usize,
        position: &Matrix3<f64>,
        velocity: &Matrix3<f64>,
    ) {
        let e = self.next_pair;
        let recorded = |k: usize, wrt: Wrt| {
            self.asm
                .pair_emissions
                .get(k)
                .filter(|em| em.wrt == wrt && em.i as usize == i && em.j as usize == j)
                .copied()
        };
        match (recorded(e, Wrt::Position), recorded(e + 1, Wrt::Velocity)) {
            (Some(em), Some(_)) if i != j => {
                self.next_pair += 2;
                self.write_damped_pair(&em, position, velocity);
            }
            _ => {
                self.add_pair(Wrt::Position, i, j, position);
                self.add_pair(Wrt::Velocity, i, j, velocity);
            }
        }
    }

    fn add_pair(&mut self, wrt: Wrt, i: usize, j: usize, block: &Matrix3<f64>) {
        if i == j {
            // Recorded as four blocks (see `Recorder`).
            let nb = -block;
            for b in [block, &nb, &nb, block] {
                self.add_block(wrt, i, i, b);
            }
            return;
        }
        let e = self.next_pair;
        self.next_pair += 1;
        match self.asm.pair_emissions.get(e) {
            Some(em) if em.wrt == wrt && em.i as usize == i && em.j as usize == j => {
                let em = *em;
                self.write_pair(&em, block);
            }
            _ => {
                let nb = -block;
                for (a, b, blk) in [(i, i, block), (i, j, &nb), (j, i, &nb), (j, j, block)] {
                    self.add_block_looked_up(wrt, a, b, blk);
                }
            }
        }
    }
}
