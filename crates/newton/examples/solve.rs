//! Solves a nonlinear chain `u_i^3 + u_i + k (2 u_i - u_{i-1} - u_{i+1}) = f_i` with Newton,
//! printing every iteration. Run with `cargo run -p timestep-newton --example solve [n]`.

use std::time::Instant;
use timestep_newton::*;

struct Chain {
    pattern: SparsePattern,
    k: f64,
    f: Vec<f64>,
}

impl Chain {
    fn new(n: usize, k: f64) -> Result<Self, NewtonError> {
        let mut entries = Vec::with_capacity(3 * n);
        for i in 0..n {
            entries.push((i, i));
            if i > 0 {
                entries.push((i, i - 1));
                entries.push((i - 1, i));
            }
        }
        let f = (0..n)
            .map(|i| 10.0 * (i as f64 / n as f64 * 6.0).sin())
            .collect();
        Ok(Self {
            pattern: SparsePattern::from_entries(n, &entries)?,
            k,
            f,
        })
    }
}

impl NonlinearProblem for Chain {
    fn dim(&self) -> usize {
        self.f.len()
    }
    fn jacobian_pattern(&self) -> &SparsePattern {
        &self.pattern
    }
    fn matrix_kind(&self) -> MatrixKind {
        MatrixKind::SymmetricPositiveDefinite
    }
    fn residual(&mut self, u: &[f64], r: &mut [f64]) {
        let n = u.len();
        for i in 0..n {
            let l = if i > 0 { u[i - 1] } else { 0.0 };
            let rr = if i + 1 < n { u[i + 1] } else { 0.0 };
            r[i] = u[i].powi(3) + u[i] + self.k * (2.0 * u[i] - l - rr) - self.f[i];
        }
    }
    fn jacobian(&mut self, u: &[f64], v: &mut [f64]) {
        let p = &self.pattern;
        for i in 0..u.len() {
            v[p.slot(i, i).unwrap()] = 3.0 * u[i] * u[i] + 1.0 + 2.0 * self.k;
            if i > 0 {
                v[p.slot(i, i - 1).unwrap()] = -self.k;
                v[p.slot(i - 1, i).unwrap()] = -self.k;
            }
        }
    }
}

struct Verbose;

impl NewtonObserver for Verbose {
    fn observe_iter(&mut self, s: &NewtonState) {
        println!(
            "  iter {:2}  |r| = {:.3e}  (prev {:.3e}, step {:.4}, cuts {})",
            s.iter, s.residual, s.prev_residual, s.step_length, s.cuts
        );
    }
    fn observe_final(&mut self, r: &NewtonReport) {
        println!("  -> {:?} after {} iterations", r.termination, r.iterations);
    }
}

fn main() -> Result<(), NewtonError> {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    let mut problem = Chain::new(n, 50.0)?;
    let mut solver = NewtonSolver::new(&problem, NewtonOptions::default())?;
    let mut u = vec![0.0; n];
    let start = Instant::now();
    solver.solve_observed(&mut problem, &mut u, &mut Verbose)?;
    let elapsed = start.elapsed().as_secs_f64();
    // `solve` returns a borrow of the report; re-borrow immutably to also read the stats.
    let report = solver.report();
    let stats = solver.linear_solver().stats();
    println!(
        "n = {n}: {} factorizations ({:?}), {} line-search cuts, {:.2} ms",
        report.factorizations,
        report.factorization_kind,
        report.line_search_cuts,
        elapsed * 1e3
    );
    println!(
        "last factorization: {:.3e} flops (estimate), LLT fallbacks: {}",
        solver.linear_solver().factor_flops(),
        stats.llt_failures
    );
    Ok(())
}
