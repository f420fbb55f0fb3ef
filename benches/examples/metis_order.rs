//! Does METIS's multilevel nested dissection order a cloth's matrix better than faer's
//! minimum degree (AMD, the default)? Linearized backward Euler's matrix on a cloth (the
//! definite tangent at dt = 1/60 s after 5 steps) is ordered both ways: METIS_NodeND
//! (metis-sys, its vendored sources built with `cc`) on the graph of free particles, each
//! particle's three unknowns then kept together, and faer's AMD on the unknowns. Prints the
//! Cholesky flops, the time of the ordering and symbolic analysis, and the median time of an
//! `f64` factorization for each (docs/newton.md, "Fill-reducing ordering").
//!
//! `cargo run --release -p timestep-benches --example metis_order -- cloth-64 [REPS] [NSEPS] [SEED]`
//! (METIS's defaults when NSEPS or SEED is not given: one separator per bisection, seed -1).
use metis_sys::{
    idx_t, moptions_et_METIS_OPTION_NSEPS, moptions_et_METIS_OPTION_NUMBERING,
    moptions_et_METIS_OPTION_SEED, rstatus_et_METIS_OK, METIS_NodeND, METIS_SetDefaultOptions,
    METIS_NOPTIONS,
};
use std::time::Instant;
use timestep_benches::{linearized_matrix, median_ms, scene};
use timestep_newton::{LinearSolver, MatrixKind, Ordering, SparsePattern};

const DT: f64 = 1.0 / 60.0;

/// METIS's nested-dissection order of the particle graph of `p` (3 unknowns per particle),
/// expanded to the unknowns: `perm[k]` is the unknown eliminated `k`-th.
fn metis_order(p: &SparsePattern, nseps: Option<idx_t>, seed: Option<idx_t>) -> Vec<usize> {
    let particles = p.dim() / 3;
    let (mut xadj, mut adjncy): (Vec<idx_t>, Vec<idx_t>) = (vec![0], Vec::new());
    for f in 0..particles {
        // The particle's neighbours: the block rows of its first column, without itself.
        let c = 3 * f;
        let mut last = usize::MAX;
        for &r in &p.row_idx()[p.col_ptr()[c]..p.col_ptr()[c + 1]] {
            let g = r / 3;
            if g != f && g != last {
                adjncy.push(g as idx_t);
                last = g;
            }
        }
        xadj.push(adjncy.len() as idx_t);
    }
    let mut options = [0 as idx_t; METIS_NOPTIONS as usize];
    let mut nvtxs = particles as idx_t;
    let (mut perm, mut iperm) = (vec![0 as idx_t; particles], vec![0 as idx_t; particles]);
    // SAFETY: the arrays are METIS's CSR graph (xadj of length n + 1, adjncy of xadj[n]
    // entries, both indices in 0..n), options of METIS_NOPTIONS entries, and perm/iperm of n.
    let status = unsafe {
        METIS_SetDefaultOptions(options.as_mut_ptr());
        options[moptions_et_METIS_OPTION_NUMBERING as usize] = 0;
        if let Some(n) = nseps {
            options[moptions_et_METIS_OPTION_NSEPS as usize] = n;
        }
        if let Some(s) = seed {
            options[moptions_et_METIS_OPTION_SEED as usize] = s;
        }
        METIS_NodeND(
            &mut nvtxs,
            xadj.as_mut_ptr(),
            adjncy.as_mut_ptr(),
            std::ptr::null_mut(),
            options.as_mut_ptr(),
            perm.as_mut_ptr(),
            iperm.as_mut_ptr(),
        )
    };
    assert_eq!(status, rstatus_et_METIS_OK, "METIS_NodeND failed");
    perm.iter()
        .flat_map(|&f| (0..3).map(move |a| 3 * f as usize + a))
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("cloth-64", String::as_str);
    let number = |k: usize, what: &str| {
        args.get(k).map(|a| {
            a.parse::<i64>()
                .unwrap_or_else(|_| panic!("{what}: a whole number"))
        })
    };
    let reps = number(1, "repetitions").unwrap_or(7).max(1) as usize;
    let nseps = number(2, "NSEPS").map(|n| n as idx_t);
    let seed = number(3, "SEED").map(|s| s as idx_t);
    let sc = scene(name);
    let (asm, values) = linearized_matrix(&sc, DT, 5);
    let p = asm.pattern();

    let kind = MatrixKind::SymmetricPositiveDefinite;
    let mut amd_flops = f64::NAN;
    for label in ["amd", "metis"] {
        let start = Instant::now();
        let ordering = match label {
            "amd" => Ordering::Amd,
            _ => Ordering::Custom(metis_order(p, nseps, seed)),
        };
        let mut solver = LinearSolver::with_ordering(p, kind, &ordering).expect("symbolic");
        let setup = 1e3 * start.elapsed().as_secs_f64();
        solver.factorize(&values).expect("factorize");
        let t = median_ms(reps, || {
            solver.factorize(&values).expect("factorize");
        });
        let flops = solver.factor_flops();
        if label == "amd" {
            amd_flops = flops;
        }
        println!(
            "{name} {label}: {flops:.3e} flops ({:.2}x AMD), ordering + symbolic {setup:.1} ms, \
             f64 factorization {t:.2} ms (median of {reps})",
            flops / amd_flops
        );
    }
}
