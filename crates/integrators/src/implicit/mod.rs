//! Implicit methods in velocity form on the free degrees of freedom (docs/methods.md, "The implicit methods").
//!
//! Backward Euler, implicit midpoint and BDF2 all solve one stage equation for the new
//! velocity `w` of the free particles:
//!   `r(w) = M (w - v_hat) - a F(x_hat + b w, c w + v_off, t*) = 0`,
//!   `J(w) = M - a c dF/dv - a b dF/dx`,
//! with `(v_hat, x_hat, v_off, a, b, c, t*)` set by the method.

mod assembly;
mod linearized_backward_euler;
mod newton_methods;
mod options;
mod retry;

pub use linearized_backward_euler::{
    LinearizedBackwardEuler, LAGGED_CG_TOLERANCE, LAGGED_MAX_BACKOFF, LAGGED_MAX_CG_ITERATIONS,
};
pub use newton_methods::{BackwardEuler, Bdf2, ImplicitMidpoint};
pub use options::{
    implicit_newton_options, ImplicitOptions, LinearSolverChoice, MAX_COEFFICIENT_CHANGE,
};

pub use assembly::{TangentAssembler, TangentMode};
use timestep_model::System;
use timestep_newton::{MatrixKind, NonlinearProblem, SparsePattern};

/// Coefficients of one stage equation (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StageCoefficients {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub t: f64,
}

/// Buffers of a stage solve, full `3n` arrays unless noted.
#[derive(Debug, Clone)]
pub(crate) struct StageBuffers {
    /// `x_hat`.
    pub x_hat: Vec<f64>,
    /// `v_hat` on the free unknowns.
    pub v_hat_free: Vec<f64>,
    /// `v_off`.
    pub v_off: Vec<f64>,
    /// Scratch: position and velocity arguments of F, and F itself.
    pub x_arg: Vec<f64>,
    pub v_arg: Vec<f64>,
    pub f: Vec<f64>,
    /// Scratch full new velocity.
    pub w_full: Vec<f64>,
}

impl StageBuffers {
    pub(crate) fn new(dof: usize, free: usize) -> Self {
        Self {
            x_hat: vec![0.0; dof],
            v_hat_free: vec![0.0; free],
            v_off: vec![0.0; dof],
            x_arg: vec![0.0; dof],
            v_arg: vec![0.0; dof],
            f: vec![0.0; dof],
            w_full: vec![0.0; dof],
        }
    }
}

/// The stage equation as a [`NonlinearProblem`] for the Newton solver.
pub(crate) struct StageProblem<'a> {
    pub system: &'a System,
    pub asm: &'a TangentAssembler,
    pub buf: &'a mut StageBuffers,
    pub coef: StageCoefficients,
    pub kind: MatrixKind,
    /// Use the incremental potential as the line-search merit (variational systems only).
    pub energy_merit: bool,
}

impl StageProblem<'_> {
    /// Fill `x_arg = x_hat + b w`, `v_arg = c w + v_off` from the free unknowns `w`.
    fn arguments(&mut self, w: &[f64]) {
        let b = &mut *self.buf;
        self.asm.scatter(w, &mut b.w_full);
        for k in 0..b.x_arg.len() {
            b.x_arg[k] = b.x_hat[k] + self.coef.b * b.w_full[k];
            b.v_arg[k] = self.coef.c * b.w_full[k] + b.v_off[k];
        }
    }
}

impl NonlinearProblem for StageProblem<'_> {
    fn dim(&self) -> usize {
        self.asm.dim()
    }

    fn jacobian_pattern(&self) -> &SparsePattern {
        self.asm.pattern()
    }

    fn matrix_kind(&self) -> MatrixKind {
        self.kind
    }

    fn residual(&mut self, w: &[f64], r: &mut [f64]) {
        self.arguments(w);
        let b = &mut *self.buf;
        self.system
            .forces_at(&b.x_arg, &b.v_arg, self.coef.t, &mut b.f);
        for (fi, &p) in self.asm.free_particles.iter().enumerate() {
            for k in 0..3 {
                let d = 3 * fi + k;
                r[d] = self.asm.mass[d] * (w[d] - b.v_hat_free[d]) - self.coef.a * b.f[3 * p + k];
            }
        }
    }

    /// Incremental potential `1/2 |w - v_hat|_M^2 + (a/b) U(x_hat + b w) + (a/c) R(.., c w + v_off)`,
    /// whose gradient is the residual when forces are `-dU/dx - dR/dv` (exactly for
    /// potentials and drag; up to the x-dependence of `R` for spring damping).
    fn merit(&mut self, w: &[f64], _r: &[f64]) -> Option<f64> {
        if !self.energy_merit {
            return None;
        }
        self.arguments(w);
        let c = self.coef;
        let b = &*self.buf;
        let mut kinetic = 0.0;
        for (d, &wd) in w.iter().enumerate() {
            let dv = wd - b.v_hat_free[d];
            kinetic += 0.5 * self.asm.mass[d] * dv * dv;
        }
        let u = self.system.potential_energy_at(&b.x_arg, &b.v_arg, c.t);
        let r = self.system.dissipation_at(&b.x_arg, &b.v_arg, c.t);
        Some(kinetic + c.a / c.b * u + c.a / c.c * r)
    }

    /// The mass matrix (on the free unknowns) as the metric of the Levenberg-Marquardt shift.
    fn shift_metric(&mut self, d: &mut [f64]) -> bool {
        d.copy_from_slice(&self.asm.mass);
        true
    }

    /// Only the lower triangle for a symmetric kind: all that `LL^T`, `LDL^T` and mixed
    /// refinement read, and the LU fallback mirrors it (docs/newton.md, "Problem interface").
    fn jacobian(&mut self, w: &[f64], values: &mut [f64]) {
        self.arguments(w);
        let c = self.coef;
        let assemble = if self.kind == MatrixKind::SymmetricPositiveDefinite {
            TangentAssembler::assemble_lower
        } else {
            TangentAssembler::assemble
        };
        assemble(
            self.asm,
            self.system,
            &self.buf.x_arg,
            &self.buf.v_arg,
            c.t,
            c.a * c.c,
            c.a * c.b,
            values,
            None,
        );
    }
}

/// The matrix kind for a system: Cholesky when the tangent is symmetric (or symmetrized).
pub(crate) fn matrix_kind(system: &System, mode: TangentMode) -> MatrixKind {
    if mode != TangentMode::Exact || system.jacobian_is_symmetric() {
        MatrixKind::SymmetricPositiveDefinite
    } else {
        MatrixKind::General
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use timestep_model::{
        DampedPair, Drag, Gravity, Particles, Spring, SpringDamping, SpringForce, State,
    };
    use timestep_newton::NonlinearProblem;

    /// A damped, dragged chain of 4 (p0 pinned) in a bent, moving configuration.
    fn chain() -> (System, State) {
        let mut system = System::new(Particles::new(vec![0.3, 0.5, 0.7, 0.2], &[0]).unwrap());
        let springs: Vec<Spring> = (0..3)
            .map(|i| Spring::new(i, i + 1, 50.0 + 10.0 * i as f64, 0.4))
            .collect();
        system.add_force(SpringForce::new(springs)).unwrap();
        system
            .add_force(SpringDamping::new(
                (0..3).map(|i| DampedPair::new(i, i + 1, 0.8)).collect(),
            ))
            .unwrap();
        system.add_force(Drag::new(0.2)).unwrap();
        system.add_force(Gravity::standard()).unwrap();
        let x = vec![0.0, 0.0, 0.0, 0.5, 0.1, 0.0, 0.8, -0.3, 0.2, 1.1, -0.2, 0.5];
        let v = vec![
            0.0, 0.0, 0.0, 0.3, -1.0, 0.2, -0.5, 0.4, 1.0, 0.9, 0.1, -0.7,
        ];
        (system, State::new(x, v).unwrap())
    }

    /// Largest |J - J_fd| with central differences of step `eps` of the problem's residual.
    fn max_fd_error(problem: &mut StageProblem, w: &[f64], jac: &[Vec<f64>], eps: f64) -> f64 {
        let n = w.len();
        let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
        let mut worst = 0.0f64;
        for c in 0..n {
            let mut wp = w.to_vec();
            wp[c] += eps;
            problem.residual(&wp, &mut rp);
            let mut wm = w.to_vec();
            wm[c] -= eps;
            problem.residual(&wm, &mut rm);
            for r in 0..n {
                worst = worst.max(((rp[r] - rm[r]) / (2.0 * eps) - jac[r][c]).abs());
            }
        }
        worst
    }

    /// Dense copy of pattern values.
    fn dense(asm: &TangentAssembler, values: &[f64]) -> Vec<Vec<f64>> {
        let p = asm.pattern();
        let n = p.dim();
        let mut m = vec![vec![0.0; n]; n];
        let col_of = |s: usize| p.col_ptr().partition_point(|&c| c <= s) - 1;
        for (s, &row) in p.row_idx().iter().enumerate() {
            m[row][col_of(s)] = values[s];
        }
        m
    }

    #[test]
    fn assembled_stage_jacobian_equals_finite_differences_of_the_residual() {
        let (system, state) = chain();
        let asm = TangentAssembler::new(&system, TangentMode::Exact).unwrap();
        let mut buf = StageBuffers::new(system.dof(), asm.dim());
        // Implicit-midpoint-like coefficients exercise a, b and c at once.
        let h = 0.05;
        for k in 0..system.dof() {
            buf.x_hat[k] = state.x[k] + 0.25 * h * state.v[k];
            buf.v_off[k] = 0.5 * state.v[k];
        }
        asm.gather(&state.v, &mut buf.v_hat_free);
        let mut problem = StageProblem {
            system: &system,
            asm: &asm,
            buf: &mut buf,
            coef: StageCoefficients {
                a: h,
                b: 0.25 * h,
                c: 0.5,
                t: 0.3,
            },
            kind: MatrixKind::General,
            energy_merit: false,
        };
        let n = problem.dim();
        let mut w = vec![0.0; n];
        asm.gather(&state.v, &mut w);
        for (k, wk) in w.iter_mut().enumerate() {
            *wk += 0.1 * (k as f64).sin();
        }
        let mut values = vec![0.0; asm.pattern().nnz()];
        problem.jacobian(&w, &mut values);
        let jac = dense(&asm, &values);
        let worst = max_fd_error(&mut problem, &w, &jac, 1e-6);
        assert!(worst < 1e-7, "max |J - J_fd| = {worst}");
    }

    #[test]
    fn a_whole_scenes_backward_euler_jacobian_equals_finite_differences() {
        // cloth-5 from the scene library, moving: every force of a standard scene at once.
        let sc = timestep_scenes::builtin("cloth-5").unwrap();
        let system = &sc.system;
        let mut state = sc.initial.clone();
        for (k, v) in state.v.iter_mut().enumerate() {
            if !system.particles().is_pinned(k / 3) {
                *v = 0.3 * ((k * 7) as f64).sin();
            }
        }
        let asm = TangentAssembler::new(system, TangentMode::Exact).unwrap();
        let mut buf = StageBuffers::new(system.dof(), asm.dim());
        let h = 1.0 / 60.0;
        buf.x_hat.copy_from_slice(&state.x);
        asm.gather(&state.v, &mut buf.v_hat_free);
        let mut problem = StageProblem {
            system,
            asm: &asm,
            buf: &mut buf,
            coef: StageCoefficients {
                a: h,
                b: h,
                c: 1.0,
                t: h,
            },
            kind: MatrixKind::General,
            energy_merit: false,
        };
        let n = problem.dim();
        let mut w = vec![0.0; n];
        asm.gather(&state.v, &mut w);
        let mut values = vec![0.0; asm.pattern().nnz()];
        problem.jacobian(&w, &mut values);
        let jac = dense(&asm, &values);
        let worst = max_fd_error(&mut problem, &w, &jac, 1e-6);
        // Entries are O(m) = O(1/25 kg) plus dt^2 k = 1.4: compare to 1e-7 absolute.
        assert!(worst < 1e-7, "max |J - J_fd| = {worst}");
    }

    #[test]
    fn a_symmetric_stage_jacobian_writes_the_lower_triangle_with_the_full_assemblys_bits() {
        // cloth-5, moving, every tangent the Newton methods factor by Cholesky.
        let sc = timestep_scenes::builtin("cloth-5").unwrap();
        let system = &sc.system;
        let mut state = sc.initial.clone();
        for (k, v) in state.v.iter_mut().enumerate() {
            if !system.particles().is_pinned(k / 3) {
                *v = 0.3 * ((k * 7) as f64).sin();
            }
        }
        for mode in [TangentMode::Symmetric, TangentMode::Definite] {
            let asm = TangentAssembler::new(system, mode).unwrap();
            let mut buf = StageBuffers::new(system.dof(), asm.dim());
            let h = 1.0 / 60.0;
            buf.x_hat.copy_from_slice(&state.x);
            asm.gather(&state.v, &mut buf.v_hat_free);
            let coef = StageCoefficients {
                a: h,
                b: h,
                c: 1.0,
                t: h,
            };
            let mut problem = StageProblem {
                system,
                asm: &asm,
                buf: &mut buf,
                coef,
                kind: matrix_kind(system, mode),
                energy_merit: false,
            };
            assert_eq!(problem.kind, MatrixKind::SymmetricPositiveDefinite);
            let mut w = vec![0.0; problem.dim()];
            asm.gather(&state.v, &mut w);
            // A sentinel in every slot: the upper triangle must keep it.
            let mut values = vec![7.0; asm.pattern().nnz()];
            problem.jacobian(&w, &mut values);
            let mut full = vec![0.0; asm.pattern().nnz()];
            let (x, v) = (&problem.buf.x_arg, &problem.buf.v_arg);
            asm.assemble(system, x, v, coef.t, h, h * h, &mut full, None);
            let p = asm.pattern();
            for col in 0..p.dim() {
                for s in p.col_ptr()[col]..p.col_ptr()[col + 1] {
                    let expect = if p.row_idx()[s] >= col { full[s] } else { 7.0 };
                    assert_eq!(values[s].to_bits(), expect.to_bits(), "{mode:?} slot {s}");
                }
            }
        }
    }

    #[test]
    fn symmetrized_tangent_is_the_symmetric_part_of_the_exact_one() {
        let (system, state) = chain();
        let exact = TangentAssembler::new(&system, TangentMode::Exact).unwrap();
        let sym = TangentAssembler::new(&system, TangentMode::Symmetric).unwrap();
        let mut ve = vec![0.0; exact.pattern().nnz()];
        let mut vs = vec![0.0; sym.pattern().nnz()];
        exact.assemble(&system, &state.x, &state.v, 0.0, 0.1, 0.01, &mut ve, None);
        sym.assemble(&system, &state.x, &state.v, 0.0, 0.1, 0.01, &mut vs, None);
        let (e, s) = (dense(&exact, &ve), dense(&sym, &vs));
        let mut asym = 0.0f64;
        for r in 0..e.len() {
            for c in 0..e.len() {
                assert!((s[r][c] - 0.5 * (e[r][c] + e[c][r])).abs() < 1e-13);
                asym = asym.max((e[r][c] - e[c][r]).abs());
            }
        }
        assert!(
            asym > 1e-6,
            "the damped chain's exact tangent should be asymmetric"
        );
    }
    /// Largest |d merit / dw - r| (central differences, step `eps`), relative to max |r|.
    fn merit_gradient_error(problem: &mut StageProblem, w: &[f64], eps: f64) -> f64 {
        let n = w.len();
        let mut r = vec![0.0; n];
        problem.residual(w, &mut r);
        let scale = r.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        let mut worst = 0.0f64;
        for c in 0..n {
            let (mut wp, mut wm) = (w.to_vec(), w.to_vec());
            wp[c] += eps;
            wm[c] -= eps;
            let dphi =
                (problem.merit(&wp, &r).unwrap() - problem.merit(&wm, &r).unwrap()) / (2.0 * eps);
            worst = worst.max((dphi - r[c]).abs());
        }
        worst / scale
    }

    #[test]
    fn the_incremental_potential_merit_has_the_residual_as_its_gradient() {
        // docs/methods.md: for variational forces (springs, drag, gravity) the merit
        // 1/2 |w - v_hat|_M^2 + (a/b) U(x_hat + b w) + (a/c) R(c w + v_off) has gradient
        // exactly r(w), so Newton's line search minimizes it. Checked for the stage
        // coefficients of backward Euler, implicit midpoint and BDF2.
        let (damped, state) = chain();
        let mut system = System::new(damped.particles().clone());
        let springs: Vec<Spring> = (0..3)
            .map(|i| Spring::new(i, i + 1, 50.0 + 10.0 * i as f64, 0.4))
            .collect();
        system.add_force(SpringForce::new(springs)).unwrap();
        system.add_force(Drag::new(0.2)).unwrap();
        system.add_force(Gravity::standard()).unwrap();
        assert!(system.is_variational());
        let h = 0.05;
        for (name, a, b, c) in [
            ("backward Euler", h, h, 1.0),
            ("implicit midpoint", h, 0.25 * h, 0.5),
            ("BDF2", 2.0 * h / 3.0, 2.0 * h / 3.0, 1.0),
        ] {
            for (sys, variational) in [(&system, true), (&damped, false)] {
                let asm = TangentAssembler::new(sys, TangentMode::Exact).unwrap();
                let mut buf = StageBuffers::new(sys.dof(), asm.dim());
                for k in 0..sys.dof() {
                    buf.x_hat[k] = state.x[k] + 0.3 * h * state.v[k];
                    buf.v_off[k] = (1.0 - c) * state.v[k];
                }
                asm.gather(&state.v, &mut buf.v_hat_free);
                let mut problem = StageProblem {
                    system: sys,
                    asm: &asm,
                    buf: &mut buf,
                    coef: StageCoefficients { a, b, c, t: 0.3 },
                    kind: MatrixKind::General,
                    energy_merit: true,
                };
                let mut w = vec![0.0; problem.dim()];
                asm.gather(&state.v, &mut w);
                for (k, wk) in w.iter_mut().enumerate() {
                    *wk += 0.7 * (k as f64 * 1.3).sin();
                }
                let error = merit_gradient_error(&mut problem, &w, 1e-6);
                if variational {
                    // Central differences: O(eps^2) truncation plus round-off of phi / eps.
                    assert!(error < 1e-7, "{name}: |grad phi - r| / |r| = {error}");
                } else {
                    // Spring damping's R depends on x: not a gradient system, which is why
                    // such scenes use |r|^2 / 2 (is_variational() is false).
                    assert!(!sys.is_variational());
                    assert!(error > 1e-4, "{name}: spring damping looks variational");
                }
            }
        }
    }
}
