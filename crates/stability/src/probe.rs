//! The linear test problems, stepped by each method's own code.
use crate::StabilityError;
use nalgebra::{DMatrix, Matrix2};
use num_complex::Complex64;
use timestep_integrators::{ButcherTableau, ExplicitRk, Integrator, OdeSystem, Stepper};
use timestep_model::{
    Drag, Force, JacobianSink, Matrix3, ModelError, Particles, Snapshot, Spring, SpringForce,
    State, System, Wrt,
};

/// Stable when the spectral radius is at most `1 + STABLE_TOL` (round-off of one probe step).
pub const STABLE_TOL: f64 = 1e-12;

/// Negative drag `f_i = +a v_i` (anti-damping), so that probes reach the right half-plane.
#[derive(Debug, Clone, Copy)]
struct AntiDrag {
    a: f64,
}

impl Force for AntiDrag {
    fn name(&self) -> &'static str {
        "anti-drag"
    }
    fn validate(&self, _n: usize) -> Result<(), ModelError> {
        Ok(())
    }
    fn add_forces(&self, s: &Snapshot, f: &mut [f64]) {
        for (i, &m) in s.mass.iter().enumerate() {
            if m.is_finite() {
                for k in 0..3 {
                    f[3 * i + k] += self.a * s.v[3 * i + k];
                }
            }
        }
    }
    fn add_jacobian(&self, s: &Snapshot, sink: &mut dyn JacobianSink) {
        let block = Matrix3::identity() * self.a;
        for (i, &m) in s.mass.iter().enumerate() {
            if m.is_finite() {
                sink.add_block(Wrt::Velocity, i, i, &block);
            }
        }
    }
    fn is_passive(&self) -> bool {
        false
    }
    fn jacobian_is_symmetric(&self) -> bool {
        true
    }
    fn depends_on_velocity(&self) -> bool {
        true
    }
}

/// The harmonic-oscillator test problem as a [`System`], like the `oscillator` scene: p0 pinned
/// at the origin, p1 of mass `m` (kg) on a linear spring `k` (N/m, rest length 0), drag `c`
/// (kg/s). A negative `c` is anti-damping (a force `+|c| v`), used to probe the right half-plane.
pub fn oscillator_system(k: f64, c: f64, m: f64) -> Result<System, StabilityError> {
    let mut system = System::new(Particles::new(vec![1.0, m], &[0])?);
    system.add_force(SpringForce::new(vec![Spring::new(0, 1, k, 0.0)]))?;
    if c > 0.0 {
        system.add_force(Drag::new(c))?;
    } else if c < 0.0 {
        system.add_force(AntiDrag { a: -c })?;
    }
    Ok(system)
}

/// The amplification matrix of one step on the test oscillator, in `(x, v)` of the free particle
/// (2x2), or `(x_n, v_n, x_n-1, v_n-1)` for a method with one step of history (4x4 companion).
#[derive(Debug, Clone, PartialEq)]
pub struct Amplification {
    /// The matrix, row-major via nalgebra.
    pub matrix: DMatrix<f64>,
}

impl Amplification {
    /// Largest modulus of the eigenvalues.
    pub fn spectral_radius(&self) -> f64 {
        let a = &self.matrix;
        if a.nrows() == 2 {
            let m = Matrix2::new(a[(0, 0)], a[(0, 1)], a[(1, 0)], a[(1, 1)]);
            spectral_radius_2x2(&m)
        } else {
            a.complex_eigenvalues()
                .iter()
                .map(|z| z.norm())
                .fold(0.0, f64::max)
        }
    }

    /// Determinant (phase-space area factor of one step for the 2x2 matrix).
    pub fn determinant(&self) -> f64 {
        self.matrix.determinant()
    }

    /// True when the spectral radius is at most `1 + STABLE_TOL`.
    pub fn is_stable(&self) -> bool {
        self.spectral_radius() <= 1.0 + STABLE_TOL
    }
}

/// Spectral radius of a real 2x2 matrix from its trace and determinant.
pub fn spectral_radius_2x2(m: &Matrix2<f64>) -> f64 {
    let tr = m[(0, 0)] + m[(1, 1)];
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    let disc = 0.25 * tr * tr - det;
    if disc >= 0.0 {
        0.5 * tr.abs() + disc.sqrt()
    } else {
        det.sqrt()
    }
}

/// A method set up on the test oscillator, re-usable across probe points of one `(k, c)`.
struct OscillatorRun {
    system: System,
    stepper: Box<dyn Stepper>,
}

impl OscillatorRun {
    fn new(method: &dyn Integrator, k: f64, c: f64) -> Result<Self, StabilityError> {
        let system = oscillator_system(k, c, 1.0)?;
        let stepper = method.init(&system)?;
        Ok(Self { system, stepper })
    }

    fn state(x: f64, v: f64, t: f64) -> State {
        State {
            x: vec![0.0, 0.0, 0.0, x, 0.0, 0.0],
            v: vec![0.0, 0.0, 0.0, v, 0.0, 0.0],
            t,
        }
    }

    /// One step of size `dt` from `(x, v)` (and `(xp, vp)` one step back when `prev`).
    fn step(
        &mut self,
        dt: f64,
        now: (f64, f64),
        prev: Option<(f64, f64)>,
    ) -> Result<(f64, f64), StabilityError> {
        self.stepper.reset();
        if let Some((xp, vp)) = prev {
            let previous = Self::state(xp, vp, -dt);
            if !self.stepper.set_previous(&previous, dt) {
                return Err(StabilityError::History {
                    method: "(set_previous refused)".into(),
                    history: self.stepper.history_len(),
                });
            }
        }
        let mut state = Self::state(now.0, now.1, 0.0);
        self.stepper.step(&self.system, &mut state, dt)?;
        Ok((state.x[3], state.v[3]))
    }
}

/// The amplification matrix of `method` on `x'' = -k x - c x'` (unit mass) for one step of
/// `dt = 1` s: columns are single steps from the unit states, the method's own `step`.
/// In oscillator terms `k = (w dt)^2` and `c = 2 zeta (w dt)`.
pub fn amplification_kc(
    method: &dyn Integrator,
    k: f64,
    c: f64,
) -> Result<Amplification, StabilityError> {
    let mut run = OscillatorRun::new(method, k, c)?;
    let history = run.stepper.history_len();
    let dt = 1.0;
    let matrix = match history {
        0 => {
            let (a, b) = run.step(dt, (1.0, 0.0), None)?;
            let (c2, d) = run.step(dt, (0.0, 1.0), None)?;
            DMatrix::from_row_slice(2, 2, &[a, c2, b, d])
        }
        1 => {
            let mut m = DMatrix::zeros(4, 4);
            for col in 0..4 {
                let mut e = [0.0; 4];
                e[col] = 1.0;
                let (x1, v1) = run.step(dt, (e[0], e[1]), Some((e[2], e[3])))?;
                m[(0, col)] = x1;
                m[(1, col)] = v1;
            }
            m[(2, 0)] = 1.0;
            m[(3, 1)] = 1.0;
            m
        }
        h => {
            return Err(StabilityError::History {
                method: method.info().name.into(),
                history: h,
            })
        }
    };
    Ok(Amplification { matrix })
}

/// The amplification matrix of `method` on the damped oscillator at `w dt` and damping ratio
/// `zeta` (negative: anti-damped). `w dt = 0` gives the identity.
pub fn amplification(
    method: &dyn Integrator,
    w_dt: f64,
    zeta: f64,
) -> Result<Amplification, StabilityError> {
    if w_dt == 0.0 {
        let n = if method_history(method)? == 1 { 4 } else { 2 };
        return Ok(Amplification {
            matrix: DMatrix::identity(n, n),
        });
    }
    amplification_kc(method, w_dt * w_dt, 2.0 * zeta * w_dt)
}

/// Steps of history of `method` (from a stepper set up on the test oscillator).
pub fn method_history(method: &dyn Integrator) -> Result<usize, StabilityError> {
    Ok(method
        .init(&oscillator_system(1.0, 0.0, 1.0)?)?
        .history_len())
}

/// Spectral radius of the amplification on the damped oscillator at `(w dt, zeta)`.
pub fn oscillator_radius(
    method: &dyn Integrator,
    w_dt: f64,
    zeta: f64,
) -> Result<f64, StabilityError> {
    Ok(amplification(method, w_dt, zeta)?.spectral_radius())
}

/// `y' = lambda y` for complex `lambda = re + i im`, as the real system `[re -im; im re]`.
#[derive(Debug, Clone, Copy)]
pub struct ScalarTestOde {
    /// Real part of lambda.
    pub re: f64,
    /// Imaginary part of lambda.
    pub im: f64,
}

impl OdeSystem for ScalarTestOde {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, y: &[f64], dydt: &mut [f64]) {
        dydt[0] = self.re * y[0] - self.im * y[1];
        dydt[1] = self.im * y[0] + self.re * y[1];
    }
}

/// The first-order (Runge-Kutta) form of a registered method or embedded pair, if it has one
/// (a pair at a fixed step: its higher-order weights).
pub fn first_order_method(name: &str) -> Option<ExplicitRk> {
    [
        ExplicitRk::forward_euler(),
        ExplicitRk::heun(),
        ExplicitRk::midpoint(),
        ExplicitRk::rk4(),
    ]
    .into_iter()
    .chain(timestep_integrators::embedded_pairs())
    .find(|rk| rk.tableau.name == name)
}

/// Probed stability function: one step of `rk`'s own `step_ode` on `y' = lambda y` from
/// `y = 1` with `dt = 1`, `z = lambda dt`.
pub fn probed_r(rk: &ExplicitRk, z: Complex64) -> Complex64 {
    let mut cache = rk.cache(2);
    let mut y = [1.0, 0.0];
    let ode = ScalarTestOde { re: z.re, im: z.im };
    rk.step_ode(&mut cache, &ode, 0.0, &mut y, 1.0);
    Complex64::new(y[0], y[1])
}

/// Analytic stability function of an explicit tableau: `R(z) = 1 + z b^T (I - z A)^-1 1`
/// (forward substitution, `A` strictly lower triangular).
pub fn analytic_r(tableau: &ButcherTableau, z: Complex64) -> Complex64 {
    let s = tableau.stages();
    let mut k: Vec<Complex64> = Vec::with_capacity(s);
    for i in 0..s {
        let mut acc = Complex64::new(1.0, 0.0);
        for (j, &a) in tableau.a[i].iter().enumerate() {
            acc += z * a * k[j];
        }
        k.push(acc);
    }
    let sum: Complex64 = tableau.b.iter().zip(&k).map(|(&b, &kk)| b * kk).sum();
    Complex64::new(1.0, 0.0) + z * sum
}
