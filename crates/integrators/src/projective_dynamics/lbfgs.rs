//! L-BFGS on backward Euler's incremental potential with projective dynamics' matrix as the
//! initial Hessian (Liu, Bouaziz, Kavan 2017): two-loop recursion, Armijo backtracking, the
//! update skipped when `s . y <= 0`, history restarted every step.
use super::global::{GlobalFactor, PINNED};
use super::solve_error;
use crate::StepError;
use timestep_kernels::PdSprings;

/// Armijo's sufficient-decrease constant.
const ARMIJO: f64 = 1e-4;

/// Most halvings of one line search.
const MAX_HALVINGS: usize = 30;

/// The inertial and drag part of the incremental potential:
/// `m/(2h^2) |X - y|^2 + drag/(2h) |X - x|^2` over the free particles.
pub(crate) struct Inertia<'a> {
    pub free_index: &'a [usize],
    pub nf: usize,
    /// Inertial target, column-major.
    pub y: &'a [f64],
    /// Start positions, column-major.
    pub x0: &'a [f64],
    /// Drag (kg/s).
    pub drag: f64,
    /// Masses of every particle (kg).
    pub masses: &'a [f64],
    /// Step (s).
    pub h: f64,
}

impl Inertia<'_> {
    /// Energy at `xs`, its gradient written to `grad` (overwritten).
    fn energy_and_gradient(&self, xs: &[f64], grad: &mut [f64]) -> f64 {
        let nf = self.nf;
        let (inv_h2, drag_h) = (1.0 / (self.h * self.h), self.drag / self.h);
        let mut energy = 0.0;
        for (p, &row) in self.free_index.iter().enumerate() {
            if row == PINNED {
                continue;
            }
            let m = self.masses[p] * inv_h2;
            for c in 0..3 {
                let at = c * nf + row;
                let (dy, dx) = (xs[at] - self.y[at], xs[at] - self.x0[at]);
                energy += 0.5 * (m * (dy * dy) + drag_h * (dx * dx));
                grad[at] = m * dy + drag_h * dx;
            }
        }
        energy
    }
}

/// L-BFGS buffers: the history and the vectors of one iteration.
pub(crate) struct Lbfgs {
    s: Vec<Vec<f64>>,
    y: Vec<Vec<f64>>,
    rho: Vec<f64>,
    alpha: Vec<f64>,
    /// Pairs held, and the slot of the newest.
    len: usize,
    newest: usize,
    grad: Vec<f64>,
    trial_grad: Vec<f64>,
    trial: Vec<f64>,
    dir: Vec<f64>,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(p, q)| p * q).sum()
}

impl Lbfgs {
    /// Buffers for `m` unknowns and `history` pairs.
    pub fn new(m: usize, history: usize) -> Self {
        Self {
            s: vec![vec![0.0; m]; history],
            y: vec![vec![0.0; m]; history],
            rho: vec![0.0; history],
            alpha: vec![0.0; history],
            len: 0,
            newest: 0,
            grad: vec![0.0; m],
            trial_grad: vec![0.0; m],
            trial: vec![0.0; m],
            dir: vec![0.0; m],
        }
    }

    /// Forget the history.
    pub fn clear(&mut self) {
        self.len = 0;
        self.newest = 0;
    }

    /// `dir = -H grad` by the two-loop recursion, `H_0 = A^-1` (one solve).
    fn direction(&mut self, global: &mut GlobalFactor) -> Result<(), StepError> {
        let history = self.s.len();
        self.dir.copy_from_slice(&self.grad);
        for back in 0..self.len {
            let k = (self.newest + history - back) % history;
            self.alpha[k] = self.rho[k] * dot(&self.s[k], &self.dir);
            for (d, y) in self.dir.iter_mut().zip(&self.y[k]) {
                *d -= self.alpha[k] * y;
            }
        }
        global.solve(&mut self.dir).map_err(solve_error)?;
        for forward in (0..self.len).rev() {
            let k = (self.newest + history - forward) % history;
            let beta = self.rho[k] * dot(&self.y[k], &self.dir);
            for (d, s) in self.dir.iter_mut().zip(&self.s[k]) {
                *d += (self.alpha[k] - beta) * s;
            }
        }
        for d in &mut self.dir {
            *d = -*d;
        }
        Ok(())
    }

    /// Energy and gradient of the whole incremental potential at `xs` into `grad`.
    fn evaluate(
        xs: &[f64],
        x: &[f64],
        inertia: &Inertia,
        springs: &PdSprings,
        grad: &mut [f64],
    ) -> f64 {
        inertia.energy_and_gradient(xs, grad) + springs.energy_and_gradient(xs, x, grad)
    }

    /// `iterations` L-BFGS iterations from `xs` (updated in place); pinned ends from `x`.
    /// Returns the linear solves made.
    pub fn minimize(
        &mut self,
        iterations: usize,
        xs: &mut [f64],
        x: &[f64],
        inertia: &Inertia,
        springs: &PdSprings,
        global: &mut GlobalFactor,
    ) -> Result<u64, StepError> {
        self.clear();
        let mut solves = 0;
        let mut energy = Self::evaluate(xs, x, inertia, springs, &mut self.grad);
        for _ in 0..iterations {
            self.direction(global)?;
            solves += 1;
            let mut slope = dot(&self.grad, &self.dir);
            if slope.is_nan() || slope >= 0.0 {
                // Not a descent direction: restart from the preconditioned gradient.
                self.clear();
                self.direction(global)?;
                solves += 1;
                slope = dot(&self.grad, &self.dir);
                if slope.is_nan() || slope >= 0.0 {
                    break;
                }
            }
            let mut t = 1.0;
            let mut accepted = None;
            for _ in 0..MAX_HALVINGS {
                for ((tr, x0), d) in self.trial.iter_mut().zip(xs.iter()).zip(&self.dir) {
                    *tr = x0 + t * d;
                }
                let e = Self::evaluate(&self.trial, x, inertia, springs, &mut self.trial_grad);
                if e <= energy + ARMIJO * t * slope {
                    accepted = Some(e);
                    break;
                }
                t *= 0.5;
            }
            // No decrease within round-off: converged as far as f64 energies can tell.
            let Some(e) = accepted else { break };
            self.push(xs);
            xs.copy_from_slice(&self.trial);
            std::mem::swap(&mut self.grad, &mut self.trial_grad);
            energy = e;
        }
        Ok(solves)
    }

    /// Store `s = trial - xs`, `y = trial_grad - grad` unless `s . y <= 0`.
    fn push(&mut self, xs: &[f64]) {
        let pairs = self
            .trial
            .iter()
            .zip(xs)
            .zip(self.trial_grad.iter().zip(&self.grad));
        let sy: f64 = pairs.map(|((tr, x0), (gt, g))| (tr - x0) * (gt - g)).sum();
        // Skipped when not positive, or so small that 1 / (s . y) overflows (a state decayed
        // to subnormal numbers).
        let rho = 1.0 / sy;
        if sy.is_nan() || sy <= 0.0 || !rho.is_finite() {
            return;
        }
        let history = self.s.len();
        let k = (self.newest + 1) % history;
        let pairs = self
            .trial
            .iter()
            .zip(xs)
            .zip(self.trial_grad.iter().zip(&self.grad));
        for ((s, y), ((tr, x0), (gt, g))) in
            self.s[k].iter_mut().zip(self.y[k].iter_mut()).zip(pairs)
        {
            *s = tr - x0;
            *y = gt - g;
        }
        self.rho[k] = rho;
        self.newest = k;
        self.len = (self.len + 1).min(history);
    }
}
