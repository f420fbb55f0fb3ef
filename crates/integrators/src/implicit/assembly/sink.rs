//! The sink that writes the blocks the forces report into the slots of the pattern, and the
//! record of where each reported block goes.
use super::{TangentAssembler, NO_SLOT};
use timestep_model::{JacobianSink, Matrix3, Wrt};

/// One block the forces report, and where its three columns start in the values array.
#[derive(Debug, Clone, Copy)]
pub(super) struct Emission {
    pub wrt: Wrt,
    pub i: u32,
    pub j: u32,
    /// Slot of entry (3 fi, 3 fj + c) for c = 0..3; rows 3 fi + 1, + 2 follow it.
    pub slots: [u32; 3],
    /// Slots of the transposed block (j, i), used when symmetrizing.
    pub slots_t: [u32; 3],
    /// Where block (i, j) lies: below, on or above the block diagonal.
    pub side: BlockSide,
}

/// One pair a force reports through [`JacobianSink::add_pair`] (`+B` at ii and jj, `-B` at
/// ij and ji), with the slots its off-diagonal blocks go to.
#[derive(Debug, Clone, Copy)]
pub(super) struct PairEmission {
    pub wrt: Wrt,
    pub i: u32,
    pub j: u32,
    /// Free indices of `i` and `j`, `NO_SLOT` when pinned.
    pub fi: u32,
    pub fj: u32,
    /// Slots of the off-diagonal block below the block diagonal, `(max(fi, fj), min(fi, fj))`,
    /// per column as in [`Emission::slots`]; `NO_SLOT` when either end is pinned.
    pub lower: [u32; 3],
    /// Slots of the block above it, `(min, max)`.
    pub upper: [u32; 3],
}

/// Position of a 3x3 block `(fi, fj)` of free unknowns relative to the block diagonal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum BlockSide {
    /// Below the block diagonal (`fi > fj`).
    Lower,
    /// On it.
    Diagonal,
    /// Above it.
    Upper,
}

impl BlockSide {
    /// Where block `(fi, fj)` lies.
    pub fn of(fi: u32, fj: u32) -> Self {
        match fi.cmp(&fj) {
            std::cmp::Ordering::Greater => BlockSide::Lower,
            std::cmp::Ordering::Equal => BlockSide::Diagonal,
            std::cmp::Ordering::Less => BlockSide::Upper,
        }
    }
}

/// The sink the forces write their Jacobian blocks into during one assembly: each block into
/// its recorded slots, scaled by `-beta` (position) or `-alpha` (velocity).
pub(super) struct AssemblySink<'a> {
    pub asm: &'a TangentAssembler,
    pub values: &'a mut [f64],
    pub coef_x: f64,
    pub coef_v: f64,
    pub next: usize,
    pub next_pair: usize,
    pub outside_pattern: bool,
    pub kv: Option<(&'a [f64], &'a mut [f64])>,
    pub lower_only: bool,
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
