//! Order conditions of the Butcher tableaus (Butcher's rooted-tree conditions up to order 4).
use timestep_integrators::ButcherTableau;

fn conditions(t: &ButcherTableau) -> Vec<(u32, f64)> {
    let s = t.stages();
    let a = |i: usize, j: usize| if j < t.a[i].len() { t.a[i][j] } else { 0.0 };
    let (b, c) = (&t.b, &t.c);
    let sum = |f: &dyn Fn(usize) -> f64| (0..s).map(f).sum::<f64>();
    let ac = |i: usize| sum(&|j| a(i, j) * c[j]);
    vec![
        (1, sum(&|i| b[i]) - 1.0),
        (2, sum(&|i| b[i] * c[i]) - 0.5),
        (3, sum(&|i| b[i] * c[i] * c[i]) - 1.0 / 3.0),
        (3, sum(&|i| b[i] * ac(i)) - 1.0 / 6.0),
        (4, sum(&|i| b[i] * c[i].powi(3)) - 0.25),
        (4, sum(&|i| b[i] * c[i] * ac(i)) - 1.0 / 8.0),
        (
            4,
            sum(&|i| b[i] * sum(&|j| a(i, j) * c[j] * c[j])) - 1.0 / 12.0,
        ),
        (4, sum(&|i| b[i] * sum(&|j| a(i, j) * ac(j))) - 1.0 / 24.0),
    ]
}

#[test]
fn tableaus_meet_their_order_conditions_and_no_higher() {
    for t in [
        ButcherTableau::forward_euler(),
        ButcherTableau::heun(),
        ButcherTableau::midpoint(),
        ButcherTableau::rk4(),
    ] {
        let conds = conditions(&t);
        for &(p, residual) in &conds {
            if p <= t.order {
                assert!(
                    residual.abs() < 1e-15,
                    "{}: order-{p} condition off by {residual}",
                    t.name
                );
            }
        }
        if t.order < 4 {
            let next = t.order + 1;
            assert!(
                conds.iter().any(|&(p, r)| p == next && r.abs() > 1e-3),
                "{} satisfies order {next} too",
                t.name
            );
        }
    }
}

#[test]
fn malformed_tableaus_are_rejected() {
    use timestep_integrators::IntegratorError;
    // Each malformed tableau is a BadTableau naming the tableau and what does not fit.
    let cases: [(Result<ButcherTableau, IntegratorError>, &str); 4] = [
        (
            ButcherTableau::new("x", vec![vec![], vec![0.5]], vec![1.0], vec![0.0, 0.5], 1),
            "1 weights but 2 nodes and 2 rows of a",
        ),
        (
            ButcherTableau::new(
                "x",
                vec![vec![], vec![0.5]],
                vec![0.0, 1.0],
                vec![0.0, 0.7],
                2,
            ),
            "c[1] = 0.7 but row 1 of a sums to 0.5",
        ),
        (
            ButcherTableau::new("x", vec![vec![1.0]], vec![1.0], vec![0.0], 1),
            "row 0 of a has 1 entries, expected 0",
        ),
        (
            ButcherTableau::new("x", vec![], vec![], vec![], 1),
            "no stages",
        ),
    ];
    for (result, expected) in cases {
        match result {
            Err(IntegratorError::BadTableau { name, problem }) => {
                assert_eq!((name.as_str(), problem.as_str()), ("x", expected));
            }
            Err(other) => panic!("{expected}: wrong error {other:?}"),
            Ok(_) => panic!("{expected}: accepted"),
        }
    }
}

/// A rooted tree as the sorted list of its subtrees (canonical form).
#[derive(Clone, PartialEq, Eq, PartialOrd, Ord, Debug)]
struct Tree(Vec<Tree>);

impl Tree {
    fn order(&self) -> usize {
        1 + self.0.iter().map(Tree::order).sum::<usize>()
    }
    /// Butcher's density gamma(t) = |t| prod gamma(children).
    fn density(&self) -> f64 {
        self.order() as f64 * self.0.iter().map(Tree::density).product::<f64>()
    }
    /// Stage vector of the tree: Phi_i = prod over children u of sum_j a_ij Phi_j(u).
    fn stage_weights(&self, a: &dyn Fn(usize, usize) -> f64, s: usize) -> Vec<f64> {
        let mut w = vec![1.0; s];
        for child in &self.0 {
            let inner = child.stage_weights(a, s);
            for (i, wi) in w.iter_mut().enumerate() {
                *wi *= (0..s).map(|j| a(i, j) * inner[j]).sum::<f64>();
            }
        }
        w
    }
}

/// Every rooted tree with at most `max` vertices (1, 1, 2, 4, 9 of orders 1 ... 5).
fn trees(max: usize) -> Vec<Tree> {
    // Multisets of subtrees with a total of n - 1 vertices, built from the smaller trees.
    let mut by_order: Vec<Vec<Tree>> = vec![vec![], vec![Tree(vec![])]];
    for n in 2..=max {
        let smaller: Vec<Tree> = by_order[1..n].iter().flatten().cloned().collect();
        let mut found: Vec<Tree> = Vec::new();
        fn extend(
            rest: usize,
            from: usize,
            smaller: &[Tree],
            acc: &mut Vec<Tree>,
            found: &mut Vec<Tree>,
        ) {
            if rest == 0 {
                let mut c = acc.clone();
                c.sort();
                let t = Tree(c);
                if !found.contains(&t) {
                    found.push(t);
                }
                return;
            }
            for (k, t) in smaller.iter().enumerate().skip(from) {
                if t.order() <= rest {
                    acc.push(t.clone());
                    extend(rest - t.order(), k, smaller, acc, found);
                    acc.pop();
                }
            }
        }
        extend(n - 1, 0, &smaller, &mut Vec::new(), &mut found);
        by_order.push(found);
    }
    by_order.into_iter().flatten().collect()
}

/// Largest residual `|b^T Phi(t) - 1/gamma(t)|` over the trees of each order 1 ... 5.
fn residuals(t: &ButcherTableau, b: &[f64]) -> [f64; 5] {
    let s = t.stages();
    let a = |i: usize, j: usize| if j < t.a[i].len() { t.a[i][j] } else { 0.0 };
    let mut worst = [0.0f64; 5];
    for tree in trees(5) {
        let phi = tree.stage_weights(&a, s);
        let r = (b.iter().zip(&phi).map(|(b, p)| b * p).sum::<f64>() - 1.0 / tree.density()).abs();
        let p = tree.order() - 1;
        worst[p] = worst[p].max(r);
    }
    worst
}

#[test]
fn there_are_seventeen_trees_up_to_order_five() {
    let counts: Vec<usize> = (1..=5)
        .map(|p| trees(5).iter().filter(|t| t.order() == p).count())
        .collect();
    assert_eq!(counts, [1, 1, 2, 4, 9]);
}

#[test]
fn embedded_pairs_meet_the_order_conditions_of_both_weight_sets() {
    // Tsitouras' coefficients are 16-digit decimals, not rationals: their residuals are
    // round-off of the printed digits (about 1e-15 here), so the bound is 1e-12.
    for t in [
        ButcherTableau::bs3(),
        ButcherTableau::dopri5(),
        ButcherTableau::tsit5(),
    ] {
        let pair = t.embedded.clone().expect("a pair");
        assert!(pair.fsal, "{} is FSAL", t.name);
        for (b, order, what) in [(&t.b, t.order, "b"), (&pair.b_hat, pair.order, "b^")] {
            let r = residuals(&t, b);
            for p in 1..=order as usize {
                assert!(
                    r[p - 1] < 1e-12,
                    "{} {what}: order-{p} conditions off by {}",
                    t.name,
                    r[p - 1]
                );
            }
            if (order as usize) < 5 {
                assert!(
                    r[order as usize] > 1e-4,
                    "{} {what} satisfies order {} too",
                    t.name,
                    order + 1
                );
            }
        }
        // The dense output at theta = 1 is the step itself, and it is of its order at
        // every theta: b_i(theta) satisfies the quadrature conditions sum b_i(theta) c_i^(k-1)
        // = theta^k / k for k <= order.
        let dense = pair.dense.expect("dense output");
        for theta in [0.25, 0.5, 0.8] {
            let bt: Vec<f64> = dense
                .coefficients
                .iter()
                .map(|p| p.iter().rev().fold(0.0, |acc, &c| (acc + c) * theta))
                .collect();
            for k in 1..=dense.order as i32 {
                let q: f64 = bt.iter().zip(&t.c).map(|(b, c)| b * c.powi(k - 1)).sum();
                assert!(
                    (q - theta.powi(k) / f64::from(k)).abs() < 1e-12,
                    "{} dense output at theta {theta}: quadrature order {k} off by {}",
                    t.name,
                    q - theta.powi(k) / f64::from(k)
                );
            }
        }
    }
}
