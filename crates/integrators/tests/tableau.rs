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
