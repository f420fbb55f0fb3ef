#![cfg(feature = "parallel")]
//! Both cores: `set_threads(2)` gives the same bits as the sequential solver, for the `f64`
//! and the mixed-precision paths and for `solve_preconditioned`, on a cloth matrix large enough
//! (cloth-64, 12,288 unknowns) that faer's dense supernodal kernels split their work.

use timestep_newton::{FactorPrecision, LinearSolver, MatrixKind, SparsePattern};

include!("common/cloth_matrix.rs");

fn solutions(threads: usize, precision: FactorPrecision) -> Vec<Vec<u64>> {
    let (p, v) = cloth_matrix(64, 0.0);
    let mut ls = LinearSolver::new(&p, MatrixKind::SymmetricPositiveDefinite).unwrap();
    assert_eq!(ls.cholesky_is_supernodal(), Some(true));
    ls.set_threads(threads);
    ls.set_precision(precision);
    assert_eq!(ls.threads(), threads.max(1));
    let n = p.dim();
    let b: Vec<f64> = (0..n)
        .map(|i| ((i * 37) % 101) as f64 / 50.0 - 1.0)
        .collect();
    let mut out = Vec::new();
    for k in 0..2 {
        let vk: Vec<f64> = v.iter().map(|a| a * (1.0 + 0.1 * k as f64)).collect();
        ls.factorize(&vk).unwrap();
        let mut x = b.clone();
        ls.solve_in_place(&mut x).unwrap();
        out.push(x.iter().map(|a| a.to_bits()).collect());
        let mut y = b.clone();
        ls.solve_preconditioned(&v, &mut y, 1e-12, 50).unwrap();
        out.push(y.iter().map(|a| a.to_bits()).collect());
    }
    out
}

#[test]
fn two_threads_give_the_same_bits_as_one() {
    for precision in [FactorPrecision::Double, FactorPrecision::Mixed] {
        let one = solutions(1, precision);
        let two = solutions(2, precision);
        for (k, (a, b)) in one.iter().zip(&two).enumerate() {
            let diff = a.iter().zip(b).filter(|(x, y)| x != y).count();
            assert_eq!(
                diff, 0,
                "{precision:?} solution {k}: 1 and 2 threads differ in {diff} entries"
            );
        }
    }
}
