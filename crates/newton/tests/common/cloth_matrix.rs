// Shared by tests/cloth.rs, tests/no_alloc.rs and examples/cloth_matrix.rs (via `include!`).
// Expects `SparsePattern` in scope.

/// Cloth-like matrix: an `m x m` grid of nodes with 3 dofs each, a dense 3x3 block on the
/// diagonal and for every pair of nodes at grid offset (1,0), (0,1), (1,1), (1,-1), (2,0) or (0,2)
/// (both directions), i.e. the stencil of stretch, shear and bending springs. Values are
/// pseudo-random in [-1, 1], made strictly diagonally dominant by rows. `asym = 0` gives a
/// symmetric (hence SPD) matrix; otherwise every entry below the diagonal is scaled by a factor in
/// `1 +- asym`, so the pattern stays symmetric but the values do not.
fn cloth_matrix(m: usize, asym: f64) -> (SparsePattern, Vec<f64>) {
    const OFFSETS: [(isize, isize); 6] = [(1, 0), (0, 1), (1, 1), (1, -1), (2, 0), (0, 2)];
    let mut pairs = Vec::new();
    for y in 0..m {
        for x in 0..m {
            pairs.push((x + m * y, x + m * y));
            for (dx, dy) in OFFSETS {
                let (x2, y2) = (x as isize + dx, y as isize + dy);
                if (0..m as isize).contains(&x2) && (0..m as isize).contains(&y2) {
                    pairs.push((x + m * y, x2 as usize + m * y2 as usize));
                }
            }
        }
    }
    let n = 3 * m * m;
    let mut entries = Vec::with_capacity(18 * pairs.len());
    for &(i, j) in &pairs {
        for a in 0..3 {
            for b in 0..3 {
                entries.push((3 * i + a, 3 * j + b));
                entries.push((3 * j + b, 3 * i + a));
            }
        }
    }
    let p = SparsePattern::from_entries(n, &entries).expect("valid pattern");
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = move || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut v = vec![0.0; p.nnz()];
    let mut row_sum = vec![0.0f64; n];
    for &(i, j) in &pairs {
        for a in 0..3 {
            for b in 0..3 {
                if i == j && a >= b {
                    continue; // diagonal block: each off-diagonal pair once
                }
                let (r, c) = (3 * i + a, 3 * j + b);
                let (r, c) = (r.min(c), r.max(c));
                let upper = rnd();
                let lower = upper * (1.0 + asym * rnd());
                v[p.slot(r, c).unwrap()] = upper;
                v[p.slot(c, r).unwrap()] = lower;
                row_sum[r] += upper.abs();
                row_sum[c] += lower.abs();
            }
        }
    }
    for (i, s) in row_sum.iter().enumerate() {
        v[p.slot(i, i).unwrap()] = 1.0 + s;
    }
    (p, v)
}
