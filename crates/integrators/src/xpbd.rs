//! XPBD: springs as compliant distance constraints, Gauss-Seidel passes per substep
//! (Macklin, Müller, Chentanez 2016; Macklin et al. 2019, "Small Steps in Physics
//! Simulation"). Formulas in `docs/methods.md`, section "XPBD".
use crate::method::check_step;
use crate::spring_constraints::SpringConstraints;
use crate::{
    EvalStats, Integrator, IntegratorError, MethodInfo, MethodKind, StepError, StepReport, Stepper,
};
use timestep_model::{State, System};

/// Below this fraction of the rest length (or at exactly zero length for a spring of rest
/// length 0) a spring's ends count as coincident and its constraint is skipped.
const COINCIDENT: f64 = 1e-12;

/// XPBD with `iterations` Gauss-Seidel passes over the springs per step; one step is one
/// substep. Spring damping on a spring's own pair is XPBD's constraint damping.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Xpbd {
    /// Gauss-Seidel passes over the springs per step (>= 1; default 1).
    pub iterations: usize,
}

impl Default for Xpbd {
    fn default() -> Self {
        Self { iterations: 1 }
    }
}

/// One constraint as the passes read it: the pair, `1/k`, `c/k` and the rest length.
#[derive(Debug, Clone, Copy)]
struct Constraint {
    i: usize,
    j: usize,
    rest_length: f64,
    /// Compliance per h^-2: `alpha = inv_k / h^2`.
    inv_k: f64,
    /// Damping per h^-1: `gamma = c_over_k / h`.
    c_over_k: f64,
    /// `w_i + w_j` (1/kg).
    w_sum: f64,
}

struct XpbdStepper {
    iterations: usize,
    split: SpringConstraints,
    constraints: Vec<Constraint>,
    /// Forces of everything that is not a spring (N), flat `3n`.
    f: Vec<f64>,
    x_prev: Vec<f64>,
    lambda: Vec<f64>,
    evals: u64,
}

impl Integrator for Xpbd {
    fn info(&self) -> MethodInfo {
        MethodInfo {
            name: "xpbd",
            order: 1,
            kind: MethodKind::Implicit,
            description:
                "springs as compliant constraints: predict, Gauss-Seidel passes, v = dx / dt (Macklin et al. 2016)",
            first_order_form: false,
        }
    }

    fn iterations(&self) -> Option<usize> {
        Some(self.iterations)
    }

    fn init(&self, system: &System) -> Result<Box<dyn Stepper>, IntegratorError> {
        if self.iterations == 0 {
            return Err(IntegratorError::ZeroIterations { name: "xpbd" });
        }
        let split = SpringConstraints::new(system);
        let w = system.particles().inverse_masses();
        let constraints: Vec<Constraint> = split
            .springs
            .iter()
            .filter(|d| d.spring.k > 0.0 && w[d.spring.i] + w[d.spring.j] > 0.0)
            .map(|d| Constraint {
                i: d.spring.i,
                j: d.spring.j,
                rest_length: d.spring.rest_length,
                inv_k: 1.0 / d.spring.k,
                c_over_k: d.c / d.spring.k,
                w_sum: w[d.spring.i] + w[d.spring.j],
            })
            .collect();
        let n = system.dof();
        Ok(Box::new(XpbdStepper {
            iterations: self.iterations,
            lambda: vec![0.0; constraints.len()],
            constraints,
            split,
            f: vec![0.0; n],
            x_prev: vec![0.0; n],
            evals: 0,
        }))
    }
}

impl XpbdStepper {
    /// One Gauss-Seidel pass over the constraints (step 3 of `docs/methods.md`, "XPBD").
    fn pass(&mut self, x: &mut [f64], w: &[f64], h: f64) {
        let (inv_h, inv_h2) = (1.0 / h, 1.0 / (h * h));
        let xp = &self.x_prev;
        for (c, lambda) in self.constraints.iter().zip(self.lambda.iter_mut()) {
            let (a, b) = (3 * c.i, 3 * c.j);
            let d = [x[a] - x[b], x[a + 1] - x[b + 1], x[a + 2] - x[b + 2]];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if l <= COINCIDENT * c.rest_length || l == 0.0 {
                continue;
            }
            let inv_l = 1.0 / l;
            let n = [d[0] * inv_l, d[1] * inv_l, d[2] * inv_l];
            // n . ((x_i - x_prev_i) - (x_j - x_prev_j)): the pair's relative motion this step.
            let mut motion = 0.0;
            for k in 0..3 {
                motion += n[k] * ((x[a + k] - xp[a + k]) - (x[b + k] - xp[b + k]));
            }
            let alpha = c.inv_k * inv_h2;
            let gamma = c.c_over_k * inv_h;
            let dlambda = -(l - c.rest_length + alpha * *lambda + gamma * motion)
                / ((1.0 + gamma) * c.w_sum + alpha);
            *lambda += dlambda;
            let (si, sj) = (w[c.i] * dlambda, w[c.j] * dlambda);
            for k in 0..3 {
                x[a + k] += si * n[k];
                x[b + k] -= sj * n[k];
            }
        }
    }
}

impl Stepper for XpbdStepper {
    fn step(
        &mut self,
        system: &System,
        state: &mut State,
        h: f64,
    ) -> Result<StepReport, StepError> {
        check_step(system, state, h)?;
        let w = system.particles().inverse_masses();
        // 1. Every force that is not a spring, once at (x, v, t): v += h F_other / m.
        if self.split.has_other_forces(true) {
            self.f.fill(0.0);
            self.split
                .add_other_forces(system, &state.x, &state.v, state.t, true, &mut self.f);
            self.evals += 1;
            for ((v, f), &wi) in state
                .v
                .chunks_exact_mut(3)
                .zip(self.f.chunks_exact(3))
                .zip(w)
            {
                for k in 0..3 {
                    v[k] += h * (f[k] * wi);
                }
            }
        }
        // 2. Predict: x_prev = x, x += h v for free particles.
        self.x_prev.copy_from_slice(&state.x);
        for ((x, v), &wi) in state
            .x
            .chunks_exact_mut(3)
            .zip(state.v.chunks_exact(3))
            .zip(w)
        {
            if wi > 0.0 {
                for k in 0..3 {
                    x[k] += h * v[k];
                }
            }
        }
        // 3. lambda = 0, then the passes.
        self.lambda.fill(0.0);
        for _ in 0..self.iterations {
            self.pass(&mut state.x, w, h);
        }
        // 4. v = (x - x_prev) / h for free particles.
        let inv_h = 1.0 / h;
        let moved = state.x.chunks_exact(3).zip(self.x_prev.chunks_exact(3));
        for ((v, (x, xp)), &wi) in state.v.chunks_exact_mut(3).zip(moved).zip(w) {
            if wi > 0.0 {
                for k in 0..3 {
                    v[k] = (x[k] - xp[k]) * inv_h;
                }
            }
        }
        state.t += h;
        Ok(StepReport::default())
    }

    fn stats(&self) -> EvalStats {
        EvalStats {
            force_evals: self.evals,
            ..EvalStats::default()
        }
    }
}
