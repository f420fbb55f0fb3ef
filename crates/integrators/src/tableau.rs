use crate::IntegratorError;

/// An explicit Runge-Kutta method as data: `c`, strictly lower-triangular `a`, weights `b`.
#[derive(Debug, Clone, PartialEq)]
pub struct ButcherTableau {
    /// CLI name of the method.
    pub name: &'static str,
    /// Stage coefficients, row `i` has `i` entries (explicit: strictly lower triangle).
    pub a: Vec<Vec<f64>>,
    /// Weights.
    pub b: Vec<f64>,
    /// Nodes (stage times as fractions of dt).
    pub c: Vec<f64>,
    /// Order of accuracy.
    pub order: u32,
}

impl ButcherTableau {
    /// A tableau after checking that the shapes fit (row `i` of `a` has `i` entries) and
    /// that `c_i = sum_j a_ij` (the row-sum condition every method here satisfies).
    pub fn new(
        name: &'static str,
        a: Vec<Vec<f64>>,
        b: Vec<f64>,
        c: Vec<f64>,
        order: u32,
    ) -> Result<Self, IntegratorError> {
        let s = b.len();
        let bad = |problem: String| IntegratorError::BadTableau {
            name: name.into(),
            problem,
        };
        if s == 0 {
            return Err(bad("no stages".into()));
        }
        if c.len() != s || a.len() != s {
            return Err(bad(format!(
                "{s} weights but {} nodes and {} rows of a",
                c.len(),
                a.len()
            )));
        }
        for (i, row) in a.iter().enumerate() {
            if row.len() != i {
                return Err(bad(format!(
                    "row {i} of a has {} entries, expected {i}",
                    row.len()
                )));
            }
            let sum: f64 = row.iter().sum();
            if (sum - c[i]).abs() > 1e-14 {
                return Err(bad(format!(
                    "c[{i}] = {} but row {i} of a sums to {sum}",
                    c[i]
                )));
            }
        }
        Ok(Self {
            name,
            a,
            b,
            c,
            order,
        })
    }

    /// Number of stages.
    pub fn stages(&self) -> usize {
        self.b.len()
    }

    /// Forward Euler: `y' = y + dt f(t, y)`, order 1.
    pub fn forward_euler() -> Self {
        Self::new("forward-euler", vec![vec![]], vec![1.0], vec![0.0], 1).expect("valid tableau")
    }

    /// Heun's method (explicit trapezoid): Euler predictor, trapezoid corrector, order 2.
    pub fn heun() -> Self {
        Self::new(
            "heun",
            vec![vec![], vec![1.0]],
            vec![0.5, 0.5],
            vec![0.0, 1.0],
            2,
        )
        .expect("valid tableau")
    }

    /// Explicit midpoint: `y' = y + dt f(t + dt/2, y + dt/2 f(t, y))`, order 2.
    pub fn midpoint() -> Self {
        Self::new(
            "midpoint",
            vec![vec![], vec![0.5]],
            vec![0.0, 1.0],
            vec![0.0, 0.5],
            2,
        )
        .expect("valid tableau")
    }

    /// The classic fourth-order Runge-Kutta method (Kutta 1901).
    pub fn rk4() -> Self {
        Self::new(
            "rk4",
            vec![vec![], vec![0.5], vec![0.0, 0.5], vec![0.0, 0.0, 1.0]],
            vec![1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
            vec![0.0, 0.5, 0.5, 1.0],
            4,
        )
        .expect("valid tableau")
    }
}
