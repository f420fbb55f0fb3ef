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
    /// The embedded lower-order solution of an embedded pair (`None` for a plain tableau).
    pub embedded: Option<EmbeddedPair>,
}

/// The second weight set of an embedded pair and what comes with it: the error estimate
/// `e = h sum_i (b_i - b^_i) k_i` of the step, first-same-as-last reuse, dense output and
/// the stiffness test.
#[derive(Debug, Clone, PartialEq)]
pub struct EmbeddedPair {
    /// Embedded (lower-order) weights `b^`.
    pub b_hat: Vec<f64>,
    /// Error weights `b - b^`: the estimate is `h sum_i error_weights[i] k_i`.
    pub error_weights: Vec<f64>,
    /// Order of the embedded weights (the estimate's local error is `O(h^(order + 1))`).
    pub order: u32,
    /// First same as last: the last stage is `f(t + h, y_new)` (`c = 1`, last row of `a` is
    /// `b`, last weight 0), so an accepted step's last stage is the next step's first.
    pub fsal: bool,
    /// Continuous extension `y(t + theta h) = y + h sum_i b_i(theta) k_i`, if the pair has one.
    pub dense: Option<DenseOutput>,
    /// Stiffness test from the last two stages, if the pair has one.
    pub stiffness: Option<StiffnessTest>,
}

/// Dense output: stage weights as polynomials in `theta` in `[0, 1]`,
/// `b_i(theta) = sum_k coefficients[i][k] theta^(k+1)`, with `b_i(1) = b_i`.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseOutput {
    /// Per stage, the coefficients of `theta^1, theta^2, ...`.
    pub coefficients: Vec<Vec<f64>>,
    /// Order of the interpolant (error `O(h^(order + 1))` inside a step).
    pub order: u32,
}

/// Hairer's stiffness test for a FSAL pair whose last two stages both sit at `t + h`:
/// `h |lambda| ~ h |k_s - k_(s-1)| / |g_s - g_(s-1)|` (`g` the stage values; HW II, IV.2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffnessTest {
    /// `h |lambda|` above which a step counts as held by stability: about where the
    /// method's stability region crosses the negative real axis.
    pub limit: f64,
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
            embedded: None,
        })
    }

    /// This tableau as an embedded pair with the lower-order weights `b_hat` of order
    /// `order`, after checking the lengths; the FSAL flag is read off the coefficients.
    /// `dense` (per-stage polynomial coefficients of `theta^1...`) is checked to reproduce `b`
    /// at `theta = 1`; a stiffness test needs a FSAL pair whose last two nodes are both 1.
    pub fn with_embedded(
        mut self,
        b_hat: Vec<f64>,
        order: u32,
        dense: Option<DenseOutput>,
        stiffness: Option<StiffnessTest>,
    ) -> Result<Self, IntegratorError> {
        let name = self.name;
        let bad = |problem: String| IntegratorError::BadTableau {
            name: name.into(),
            problem,
        };
        let s = self.stages();
        if b_hat.len() != s {
            return Err(bad(format!(
                "{s} weights but {} embedded weights",
                b_hat.len()
            )));
        }
        let error_weights = self.b.iter().zip(&b_hat).map(|(b, bh)| b - bh).collect();
        let fsal = s >= 2
            && self.c[s - 1] == 1.0
            && self.b[s - 1] == 0.0
            && self.a[s - 1].iter().zip(&self.b).all(|(a, b)| a == b);
        if let Some(d) = &dense {
            if d.coefficients.len() != s {
                return Err(bad(format!(
                    "{s} stages but {} dense-output polynomials",
                    d.coefficients.len()
                )));
            }
            for (i, p) in d.coefficients.iter().enumerate() {
                let at_one: f64 = p.iter().sum();
                if (at_one - self.b[i]).abs() > 1e-12 {
                    return Err(bad(format!(
                        "dense output b_{i}(1) = {at_one} but b[{i}] = {}",
                        self.b[i]
                    )));
                }
            }
        }
        if stiffness.is_some() && !(fsal && self.c[s - 2] == 1.0) {
            return Err(bad(
                "the stiffness test needs a FSAL pair whose last two nodes are 1".into(),
            ));
        }
        self.embedded = Some(EmbeddedPair {
            b_hat,
            error_weights,
            order,
            fsal,
            dense,
            stiffness,
        });
        Ok(self)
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

/// Dense output of a FSAL pair by cubic Hermite interpolation of `y0, y1, f(y0), f(y1)`
/// (order 3): `b_i(theta) = (3 theta^2 - 2 theta^3) b_i + [i = 0] (theta - 2 theta^2 + theta^3)
/// + [i = s-1] (theta^3 - theta^2)`.
fn hermite_dense(b: &[f64]) -> DenseOutput {
    let s = b.len();
    let coefficients = (0..s)
        .map(|i| {
            let first = f64::from(u8::from(i == 0));
            let last = f64::from(u8::from(i == s - 1));
            vec![
                first,
                3.0 * b[i] - 2.0 * first - last,
                -2.0 * b[i] + first + last,
            ]
        })
        .collect();
    DenseOutput {
        coefficients,
        order: 3,
    }
}

impl ButcherTableau {
    /// Bogacki-Shampine 3(2) (Bogacki & Shampine 1989, Appl. Math. Lett. 2(4)), FSAL, with
    /// the cubic Hermite interpolant as dense output (as OrdinaryDiffEq's `BS3`).
    pub fn bs3() -> Self {
        let b = vec![2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0];
        let dense = hermite_dense(&b);
        Self::new(
            "bs3",
            vec![
                vec![],
                vec![0.5],
                vec![0.0, 0.75],
                vec![2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0],
            ],
            b,
            vec![0.0, 0.5, 0.75, 1.0],
            3,
        )
        .and_then(|t| {
            t.with_embedded(
                vec![7.0 / 24.0, 0.25, 1.0 / 3.0, 0.125],
                2,
                Some(dense),
                None,
            )
        })
        .expect("valid tableau")
    }

    /// Dormand-Prince 5(4) (Dormand & Prince 1980, J. Comput. Appl. Math. 6(1); HW I, II.5,
    /// Table 5.2), FSAL, with Hairer's order-4 dense output (HW I, II.6, `contd5` of
    /// `dopri5.f`) and stiffness test at `h |lambda| > 3.25` (HW II, IV.2; `dopri5.f`).
    pub fn dopri5() -> Self {
        let b = vec![
            35.0 / 384.0,
            0.0,
            500.0 / 1113.0,
            125.0 / 192.0,
            -2187.0 / 6784.0,
            11.0 / 84.0,
            0.0,
        ];
        // Hairer's dense output y(theta) = y0 + theta r2 + theta (1 - theta) (r3 + theta (r4
        // + (1 - theta) r5)) with r2 = y1 - y0, r3 = h k1 - r2, r4 = r2 - h k7 - r3,
        // r5 = h sum d_i k_i, written as polynomial weights per stage:
        // b_i(theta) = [i=1] theta + (b_i - [i=1] + g_i + d_i) theta^2 - (g_i + 2 d_i) theta^3
        // + d_i theta^4, g_i = 2 b_i - [i=1] - [i=7].
        let d = [
            -12715105075.0 / 11282082432.0,
            0.0,
            87487479700.0 / 32700410799.0,
            -10690763975.0 / 1880347072.0,
            701980252875.0 / 199316789632.0,
            -1453857185.0 / 822651844.0,
            69997945.0 / 29380423.0,
        ];
        let coefficients = (0..7)
            .map(|i| {
                let first = f64::from(u8::from(i == 0));
                let last = f64::from(u8::from(i == 6));
                let g = 2.0 * b[i] - first - last;
                vec![first, b[i] - first + g + d[i], -(g + 2.0 * d[i]), d[i]]
            })
            .collect();
        Self::new(
            "dopri5",
            vec![
                vec![],
                vec![1.0 / 5.0],
                vec![3.0 / 40.0, 9.0 / 40.0],
                vec![44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
                vec![
                    19372.0 / 6561.0,
                    -25360.0 / 2187.0,
                    64448.0 / 6561.0,
                    -212.0 / 729.0,
                ],
                vec![
                    9017.0 / 3168.0,
                    -355.0 / 33.0,
                    46732.0 / 5247.0,
                    49.0 / 176.0,
                    -5103.0 / 18656.0,
                ],
                b[..6].to_vec(),
            ],
            b,
            vec![0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0],
            5,
        )
        .and_then(|t| {
            t.with_embedded(
                vec![
                    5179.0 / 57600.0,
                    0.0,
                    7571.0 / 16695.0,
                    393.0 / 640.0,
                    -92097.0 / 339200.0,
                    187.0 / 2100.0,
                    1.0 / 40.0,
                ],
                4,
                Some(DenseOutput {
                    coefficients,
                    order: 4,
                }),
                Some(StiffnessTest { limit: 3.25 }),
            )
        })
        .expect("valid tableau")
    }

    /// Tsitouras 5(4) (Tsitouras 2011, Comput. Math. Appl. 62(2)), FSAL, coefficients and
    /// order-4 interpolant as in OrdinaryDiffEq's `Tsit5` tableau (`tsit_tableaus.jl`);
    /// stiffness test at `h |lambda| > 3.5` (OrdinaryDiffEq's stability size 3.5068 for Tsit5).
    pub fn tsit5() -> Self {
        let b = vec![
            0.09646076681806523,
            0.01,
            0.4798896504144996,
            1.379008574103742,
            -3.290069515436081,
            2.324710524099774,
            0.0,
        ];
        let btilde = [
            -0.001780011052225777,
            -0.0008164344596567469,
            0.007880878010261995,
            -0.1447110071732629,
            0.5823571654525552,
            -0.45808210592918697,
            0.015151515151515152,
        ];
        let b_hat = b.iter().zip(&btilde).map(|(b, e)| b - e).collect();
        // r_ik of OrdinaryDiffEq's Tsit5Interp: b_i(theta) = sum_k r_ik theta^k.
        let coefficients = vec![
            vec![
                1.0,
                -2.763706197274826,
                2.9132554618219126,
                -1.0530884977290216,
            ],
            vec![0.0, 0.13169999999999998, -0.2234, 0.1017],
            vec![
                0.0,
                3.9302962368947516,
                -5.941033872131505,
                2.490627285651253,
            ],
            vec![
                0.0,
                -12.411077166933676,
                30.33818863028232,
                -16.548102889244902,
            ],
            vec![0.0, 37.50931341651104, -88.1789048947664, 47.37952196281928],
            vec![
                0.0,
                -27.896526289197286,
                65.09189467479366,
                -34.87065786149661,
            ],
            vec![0.0, 1.5, -4.0, 2.5],
        ];
        Self::new(
            "tsit5",
            vec![
                vec![],
                vec![0.161],
                vec![-0.008480655492356989, 0.335480655492357],
                vec![2.897153057105493, -6.359448489975075, 4.3622954328695815],
                vec![
                    5.325864828439257,
                    -11.748883564062828,
                    7.4955393428898365,
                    -0.09249506636175525,
                ],
                vec![
                    5.86145544294642,
                    -12.92096931784711,
                    8.159367898576159,
                    -0.071584973281401,
                    -0.028269050394068383,
                ],
                b[..6].to_vec(),
            ],
            b,
            vec![0.0, 0.161, 0.327, 0.9, 0.9800255409045097, 1.0, 1.0],
            5,
        )
        .and_then(|t| {
            t.with_embedded(
                b_hat,
                4,
                Some(DenseOutput {
                    coefficients,
                    order: 4,
                }),
                Some(StiffnessTest { limit: 3.5 }),
            )
        })
        .expect("valid tableau")
    }
}
