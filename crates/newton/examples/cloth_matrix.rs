//! Timings of the sparse linear solver on a cloth-like matrix: an N x N grid of particles with 3
//! dofs each, 3x3 blocks coupling neighbours at grid offsets up to 2 (stretch, shear, bending).
//!
//! Run with `cargo run --release -p timestep-newton --example cloth_matrix -- [N]` (default 64).
//! Prints, for `LL^T` (symmetric values) and LU (`MatrixKind::General`, nonsymmetric values):
//! nnz(A), the symbolic analysis time (`LinearSolver::new`), the mean numeric factorization and
//! solve times over 20 repetitions, `factor_flops()` and the GFLOP/s reached.

use std::time::Instant;
use timestep_newton::*;

include!("../tests/common/cloth_matrix.rs");

const REPS: usize = 20;

fn run(m: usize, kind: MatrixKind) -> Result<(), NewtonError> {
    let asym = if kind == MatrixKind::General {
        0.5
    } else {
        0.0
    };
    let (p, v) = cloth_matrix(m, asym);
    let n = p.dim();
    let t = Instant::now();
    let mut ls = LinearSolver::new(&p, kind)?;
    let t_symbolic = t.elapsed().as_secs_f64();
    let b: Vec<f64> = (0..n)
        .map(|i| ((i * 37) % 101) as f64 / 50.0 - 1.0)
        .collect();
    let mut x = b.clone();
    let used = ls.factorize(&v)?; // warm-up: grows the factor storage once
    ls.solve_in_place(&mut x)?;
    let (mut t_factor, mut t_solve) = (0.0, 0.0);
    for _ in 0..REPS {
        let t = Instant::now();
        ls.factorize(&v)?;
        t_factor += t.elapsed().as_secs_f64();
        x.copy_from_slice(&b);
        let t = Instant::now();
        ls.solve_in_place(&mut x)?;
        t_solve += t.elapsed().as_secs_f64();
    }
    let (t_factor, t_solve) = (t_factor / REPS as f64, t_solve / REPS as f64);
    let mut ax = vec![0.0; n];
    p.mul_vec(&v, &x, &mut ax);
    let res = ax
        .iter()
        .zip(&b)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let flops = ls.factor_flops();
    let variant = match used {
        FactorizationKind::Lu => ls.lu_is_supernodal(),
        _ => ls.cholesky_is_supernodal(),
    };
    let variant = if variant == Some(true) {
        "supernodal"
    } else {
        "simplicial"
    };
    println!(
        "{:<4} {variant:<10} n = {n}, nnz(A) = {}: symbolic {:.2} ms, numeric {:.2} ms, solve {:.3} ms, \
         factor_flops {:.3e}, {:.2} GFLOP/s, max|Ax-b| {res:.1e}",
        format!("{used:?}"),
        p.nnz(),
        t_symbolic * 1e3,
        t_factor * 1e3,
        t_solve * 1e3,
        flops,
        flops / t_factor * 1e-9,
    );
    Ok(())
}

fn main() -> Result<(), NewtonError> {
    let m: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(64);
    println!("cloth-{m}: {m} x {m} particles, 3x3 blocks, {REPS} repetitions (after one warm-up)");
    run(m, MatrixKind::SymmetricPositiveDefinite)?;
    run(m, MatrixKind::General)?;
    Ok(())
}
