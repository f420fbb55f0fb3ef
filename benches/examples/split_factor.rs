//! Would two threads pay if each factored one half of the cloth? Linearized backward Euler's
//! matrix on a cloth (the definite tangent at dt = 1/60 s after 5 steps) is split by a
//! straight cut across the longer side: half 1, half 2 and the separator S (the particles of
//! half 1 with a spring into half 2). Each half is factored with the separator last,
//! `B_k = A[half_k + S]` ordered by minimum degree on the half, then S in natural order, so
//! the last block of its factor gives the half's Schur complement contribution; the global
//! factor then needs the dense `S = L_1 L_1^T + L_2 L_2^T - A_SS` and its Cholesky
//! (docs/newton.md, "Threads"). Prints the flops and wall times of the whole factorization
//! (minimum degree, one thread), of each half, of both halves on two threads (and their CPU
//! time, the mean per repetition), and of the dense separator work; wall times are the median
//! of the repetitions.
//!
//! `cargo run --release -p timestep-benches --example split_factor -- cloth-64 [REPS]`
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;
use faer::sparse::SymbolicSparseColMatRef;
use faer::{Mat, Side};
use timestep_benches::{cpu_seconds, linearized_matrix, median_ms, scene};
use timestep_newton::{LinearSolver, MatrixKind, Ordering, SparsePattern};

const DT: f64 = 1.0 / 60.0;

/// The principal submatrix of the symmetric `(p, values)` on the unknowns `idx` (in that
/// order): its pattern and values.
fn submatrix(p: &SparsePattern, values: &[f64], idx: &[usize]) -> (SparsePattern, Vec<f64>) {
    let mut local = vec![usize::MAX; p.dim()];
    for (l, &g) in idx.iter().enumerate() {
        local[g] = l;
    }
    let (mut col_ptr, mut rows, mut vals) = (vec![0], Vec::new(), Vec::new());
    for &g in idx {
        let mut col: Vec<(usize, f64)> = (p.col_ptr()[g]..p.col_ptr()[g + 1])
            .filter(|&s| local[p.row_idx()[s]] != usize::MAX)
            .map(|s| (local[p.row_idx()[s]], values[s]))
            .collect();
        col.sort_by_key(|e| e.0);
        rows.extend(col.iter().map(|e| e.0));
        vals.extend(col.iter().map(|e| e.1));
        col_ptr.push(rows.len());
    }
    let pattern = SparsePattern::from_csc(idx.len(), col_ptr, rows).expect("sub-pattern");
    (pattern, vals)
}

/// An order of `p` with `m..n` (the separator) last: faer's minimum degree on `p` with the
/// separator made a clique (so eliminating a half's boundary counts the fill it causes there, a
/// stand-in for constrained minimum degree), its order of `0..m` kept, then `m..n` in order.
fn half_first_then_separator(p: &SparsePattern, m: usize) -> Vec<usize> {
    let n = p.dim();
    let (mut col_ptr, mut rows) = (vec![0usize], Vec::new());
    for c in 0..n {
        let col = &p.row_idx()[p.col_ptr()[c]..p.col_ptr()[c + 1]];
        if c < m {
            rows.extend_from_slice(col);
        } else {
            rows.extend(col.iter().copied().filter(|&r| r < m));
            rows.extend(m..n);
        }
        col_ptr.push(rows.len());
    }
    let a = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &rows);
    let (mut perm, mut perm_inv) = (vec![0usize; n], vec![0usize; n]);
    let mut mem = MemBuffer::new(amd::order_scratch::<usize>(n, rows.len()));
    amd::order(
        &mut perm,
        &mut perm_inv,
        a,
        amd::Control::default(),
        MemStack::new(&mut mem),
    )
    .expect("amd");
    let mut order: Vec<usize> = perm.into_iter().filter(|&u| u < m).collect();
    order.extend(m..n);
    order
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("cloth-64", String::as_str);
    let reps: usize = args
        .get(1)
        .map_or(Ok(9), |r| r.parse())
        .expect("repetitions: a whole number");
    let sc = scene(name);
    let (asm, values) = linearized_matrix(&sc, DT, 5);
    let p = asm.pattern();
    let n = p.dim();

    // Particles by their rest position along the longer side; half 2 above the median.
    let mut rest = vec![0.0; n];
    asm.gather(&sc.initial.x, &mut rest);
    let particles = n / 3;
    let extent = |a: usize| {
        let c = (0..particles).map(|f| rest[3 * f + a]);
        c.clone().fold(f64::MIN, f64::max) - c.fold(f64::MAX, f64::min)
    };
    let axis = (0..3)
        .max_by(|&a, &b| extent(a).total_cmp(&extent(b)))
        .unwrap();
    let mut along: Vec<f64> = (0..particles).map(|f| rest[3 * f + axis]).collect();
    along.sort_by(f64::total_cmp);
    let mid = along[particles / 2];
    let upper = |f: usize| rest[3 * f + axis] >= mid;
    let separator: Vec<bool> = (0..particles)
        .map(|f| {
            !upper(f)
                && (0..3).any(|a| {
                    let c = 3 * f + a;
                    p.row_idx()[p.col_ptr()[c]..p.col_ptr()[c + 1]]
                        .iter()
                        .any(|&r| upper(r / 3))
                })
        })
        .collect();
    let unknowns =
        |keep: &dyn Fn(usize) -> bool| -> Vec<usize> { (0..n).filter(|&u| keep(u / 3)).collect() };
    let sep = unknowns(&|f| separator[f]);
    let halves = [
        unknowns(&|f| !upper(f) && !separator[f]),
        unknowns(&|f| upper(f)),
    ];

    let kind = MatrixKind::SymmetricPositiveDefinite;
    let mut whole = LinearSolver::new(p, kind).expect("symbolic");
    whole.factorize(&values).expect("factorize");
    let t_whole = median_ms(reps, || {
        whole.factorize(&values).expect("factorize");
    });
    println!(
        "{name}: n {n}, whole (minimum degree, 1 thread): {:.3e} flops, {t_whole:.2} ms",
        whole.factor_flops()
    );

    let mut parts: Vec<(LinearSolver, Vec<f64>)> = halves
        .iter()
        .map(|h| {
            let idx: Vec<usize> = h.iter().chain(&sep).copied().collect();
            let (bp, bv) = submatrix(p, &values, &idx);
            let perm = half_first_then_separator(&bp, h.len());
            let mut s =
                LinearSolver::with_ordering(&bp, kind, &Ordering::Custom(perm)).expect("symbolic");
            s.factorize(&bv).expect("factorize");
            (s, bv)
        })
        .collect();
    for (k, (s, bv)) in parts.iter_mut().enumerate() {
        let t = median_ms(reps, || {
            s.factorize(bv).expect("factorize");
        });
        println!(
            "  half {} + separator: {} unknowns, {:.3e} flops, {t:.2} ms",
            k + 1,
            halves[k].len() + sep.len(),
            s.factor_flops()
        );
    }
    let cpu0 = cpu_seconds();
    let t_two = median_ms(reps, || {
        std::thread::scope(|scope| {
            for (s, bv) in parts.iter_mut() {
                scope.spawn(move || s.factorize(bv).expect("factorize"));
            }
        });
    });
    let cpu_two = 1e3 * (cpu_seconds() - cpu0) / reps as f64;
    println!(
        "  both halves on two threads: {t_two:.2} ms wall, {cpu_two:.2} ms CPU per repetition"
    );

    // The dense separator work: S = L1 L1^T + L2 L2^T - A_SS and its Cholesky (timed on
    // stand-in triangles of the same size, `+ I` keeping S definite).
    let ns = sep.len();
    let l = Mat::<f64>::from_fn(ns, ns, |i, j| {
        if i >= j {
            1.0 + ((i * 7 + j * 3) % 11) as f64 / 11.0
        } else {
            0.0
        }
    });
    let a_ss = Mat::<f64>::from_fn(ns, ns, |i, j| if i == j { 1.0 } else { 0.0 });
    let t_dense = median_ms(reps, || {
        let s = &l * l.transpose() + &l * l.transpose() + &a_ss;
        let _ = s.llt(Side::Lower).expect("separator Cholesky");
    });
    println!(
        "  separator {ns} unknowns: dense S and its Cholesky {t_dense:.2} ms; \
         split total {:.2} ms = {:.2}x the whole",
        t_two + t_dense,
        (t_two + t_dense) / t_whole
    );
}
