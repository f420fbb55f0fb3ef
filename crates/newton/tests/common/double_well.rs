//! The chain of double wells shared by the nonmonotone and shift tests: a gradient system
//! whose Jacobian is negative definite near the initial guesses, where `|r|^2` has non-root
//! minima. Included with `#[path = "common/double_well.rs"] mod double_well;`.
#![allow(dead_code)]

use timestep_newton::*;

/// Coupling of neighbours, `phi += EPS/2 sum (u_i - u_{i+1})^2`.
pub const EPS: f64 = 0.05;

/// `phi(u) = sum (u_i^4/4 - u_i^2 + 2 u_i) + EPS/2 sum (u_i - u_{i+1})^2`, `r = grad phi`,
/// `J = Hess phi` (tridiagonal). Each uncoupled term has its only root (and global minimum)
/// at u = -1.7693 (`u^3 - 2u + 2 = 0`); its Hessian `3u^2 - 2` is negative for `|u| < 0.816`,
/// where `|r|^2` has a local minimum with `r != 0` (at `u = 0.816`, `r = 0.911`).
pub struct DoubleWell {
    pattern: SparsePattern,
    n: usize,
    /// The metric given to the shift, if any.
    pub metric: Option<Vec<f64>>,
    /// Report `phi` as the merit (false: the solver's default `|r|^2 / 2`).
    pub potential_merit: bool,
}

impl DoubleWell {
    pub fn new(n: usize, metric: Option<Vec<f64>>) -> Self {
        let mut e = Vec::new();
        for i in 0..n {
            e.push((i, i));
            if i > 0 {
                e.push((i, i - 1));
                e.push((i - 1, i));
            }
        }
        Self {
            pattern: SparsePattern::from_entries(n, &e).unwrap(),
            n,
            metric,
            potential_merit: true,
        }
    }

    /// `J_ii = 3 u_i^2 - 2 + EPS (number of neighbours)`.
    pub fn hessian_diagonal(&self, u: &[f64], i: usize) -> f64 {
        let links = usize::from(i > 0) + usize::from(i + 1 < self.n);
        3.0 * u[i] * u[i] - 2.0 + EPS * links as f64
    }
}

impl NonlinearProblem for DoubleWell {
    fn dim(&self) -> usize {
        self.n
    }
    fn jacobian_pattern(&self) -> &SparsePattern {
        &self.pattern
    }
    fn matrix_kind(&self) -> MatrixKind {
        MatrixKind::SymmetricPositiveDefinite
    }
    fn residual(&mut self, u: &[f64], r: &mut [f64]) {
        for i in 0..self.n {
            let mut ri = u[i].powi(3) - 2.0 * u[i] + 2.0;
            if i > 0 {
                ri += EPS * (u[i] - u[i - 1]);
            }
            if i + 1 < self.n {
                ri += EPS * (u[i] - u[i + 1]);
            }
            r[i] = ri;
        }
    }
    fn jacobian(&mut self, u: &[f64], v: &mut [f64]) {
        for i in 0..self.n {
            v[self.pattern.slot(i, i).unwrap()] = self.hessian_diagonal(u, i);
            if i > 0 {
                v[self.pattern.slot(i, i - 1).unwrap()] = -EPS;
                v[self.pattern.slot(i - 1, i).unwrap()] = -EPS;
            }
        }
    }
    fn merit(&mut self, u: &[f64], _r: &[f64]) -> Option<f64> {
        if !self.potential_merit {
            return None;
        }
        let mut phi = 0.0;
        for i in 0..self.n {
            phi += u[i].powi(4) / 4.0 - u[i] * u[i] + 2.0 * u[i];
            if i + 1 < self.n {
                phi += 0.5 * EPS * (u[i] - u[i + 1]).powi(2);
            }
        }
        Some(phi)
    }
    fn shift_metric(&mut self, d: &mut [f64]) -> bool {
        match &self.metric {
            Some(m) => {
                d.copy_from_slice(m);
                true
            }
            None => false,
        }
    }
}
