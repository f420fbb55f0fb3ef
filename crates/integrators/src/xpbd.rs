//! XPBD: springs as compliant distance constraints, Gauss-Seidel passes per substep
//! (Macklin, Müller, Chentanez 2016; Macklin et al. 2019, "Small Steps in Physics
//! Simulation"). Formulas in `docs/methods.md`, section "XPBD".
use crate::method::{check_step, check_step_into};
use crate::spring_constraints::SpringConstraints;
use crate::{
    EvalStats, Integrator, IntegratorError, MethodInfo, MethodKind, StepError, StepIntoReport,
    StepReport, Stepper,
};
use timestep_kernels::{Colouring, SpringArrays, Tethers, XpbdConstraints};
use timestep_model::{State, System};

/// XPBD with `iterations` Gauss-Seidel passes over the springs per step; one step is one
/// substep. Spring damping on a spring's own pair is XPBD's constraint damping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Xpbd {
    /// Gauss-Seidel passes over the springs per step (>= 1; default 1).
    pub iterations: usize,
    /// Tethers (long-range attachments) of this slack (finite, >= 1) after the passes:
    /// each free particle kept within `slack` times its initial distance to its nearest
    /// pinned particles (`docs/methods.md`, "XPBD", "Tethers"); `None` (default): off.
    pub tethers: Option<f64>,
    /// The order a pass visits the constraints in (default [`DEFAULT_XPBD_ORDER`]).
    pub order: ConstraintOrder,
    /// Threads of the rayon pool the run is given (`timestep run --threads`); the passes
    /// split large colours across the pool they run in, so this only records the setting.
    /// `None`: the pool the caller runs the stepper in. The bits never depend on it.
    pub threads: Option<usize>,
}

/// The order XPBD's Gauss-Seidel pass visits the constraints in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ConstraintOrder {
    /// The scene's order (for `cloth-N`, the generator's).
    Scene,
    /// Greedy colours (`docs/methods.md`, "XPBD", "Coloured order"): colour 0, 1, ..., each
    /// colour in scene order; a colour's constraints are independent. The default: the
    /// better frame-budget entries at equal CPU on cloth-32 and cloth-64.
    #[default]
    Coloured,
}

impl ConstraintOrder {
    /// Every order, in CLI order.
    pub const ALL: [ConstraintOrder; 2] = [ConstraintOrder::Scene, ConstraintOrder::Coloured];

    /// The CLI name (`scene`, `coloured`).
    pub fn as_str(self) -> &'static str {
        match self {
            ConstraintOrder::Scene => "scene",
            ConstraintOrder::Coloured => "coloured",
        }
    }
}

/// XPBD's default constraint order: the one place to change it.
pub const DEFAULT_XPBD_ORDER: ConstraintOrder = ConstraintOrder::Coloured;

impl Default for Xpbd {
    fn default() -> Self {
        Self {
            iterations: 1,
            tethers: None,
            order: DEFAULT_XPBD_ORDER,
            threads: None,
        }
    }
}

/// The error of a tether slack that is not a finite number >= 1, if it is one.
pub(crate) fn check_tether_slack(slack: Option<f64>) -> Result<(), IntegratorError> {
    match slack {
        Some(slack) if !(slack.is_finite() && slack >= 1.0) => {
            Err(IntegratorError::BadTetherSlack { slack })
        }
        _ => Ok(()),
    }
}

/// The tethers of a stepper: the slack until the first step, then the tethers set up from the
/// pose that step starts from.
enum TetherState {
    Off,
    Pending(f64),
    Ready(Tethers),
}

struct XpbdStepper {
    iterations: usize,
    split: SpringConstraints,
    /// The constraints in the order the passes visit them.
    constraints: XpbdConstraints,
    /// Colour starts of the coloured order; `None` in scene order.
    colour_starts: Option<Vec<usize>>,
    tethers: TetherState,
    /// Forces of everything that is not a spring (N), flat `3n`.
    f: Vec<f64>,
    x_prev: Vec<f64>,
    lambda: Vec<f64>,
    /// The start state of [`Stepper::step`] (its buffers kept between steps).
    spare: State,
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

    fn threads(&self) -> Option<usize> {
        self.threads
    }

    fn tethers(&self) -> Option<f64> {
        self.tethers
    }

    fn constraint_order(&self) -> Option<ConstraintOrder> {
        Some(self.order)
    }

    fn init(&self, system: &System) -> Result<Box<dyn Stepper>, IntegratorError> {
        if self.iterations == 0 {
            return Err(IntegratorError::ZeroIterations { name: "xpbd" });
        }
        check_tether_slack(self.tethers)?;
        let w = system.particles().inverse_masses();
        let tethers = match self.tethers {
            None => TetherState::Off,
            Some(_) if !w.contains(&0.0) => return Err(IntegratorError::TethersWithoutPins),
            Some(slack) => TetherState::Pending(slack),
        };
        let split = SpringConstraints::new(system);
        let mut springs = SpringArrays::default();
        for d in &split.springs {
            let s = &d.spring;
            springs.push(s.i, s.j, s.k, s.rest_length, d.c);
        }
        let scene_order = XpbdConstraints::new(&springs, w);
        let (constraints, colour_starts) = match self.order {
            ConstraintOrder::Scene => (scene_order, None),
            ConstraintOrder::Coloured => {
                let (i, j) = (
                    scene_order.first_particles(),
                    scene_order.second_particles(),
                );
                // Within a colour by particle: the same bits as scene order (the colour's
                // constraints are independent), nearer memory order.
                let colouring = Colouring::greedy(i, j).by_particle(i, j);
                (
                    scene_order.permuted(&colouring.order),
                    Some(colouring.starts),
                )
            }
        };
        let n = system.dof();
        Ok(Box::new(XpbdStepper {
            iterations: self.iterations,
            lambda: vec![0.0; constraints.len()],
            constraints,
            colour_starts,
            tethers,
            split,
            f: vec![0.0; n],
            x_prev: vec![0.0; n],
            spare: State::default(),
            evals: 0,
        }))
    }
}

impl XpbdStepper {
    /// `v = v_from + h F_other / m` (`v_from` without other forces) into `v`, returning the
    /// kinetic energy of `from`, `System::kinetic_energy`'s sum term for term.
    fn kick(
        &self,
        from: &State,
        v: &mut [f64],
        (m, w): (&[f64], &[f64]),
        h: f64,
        other: bool,
    ) -> f64 {
        let mut kinetic = 0.0;
        let old = from.v.chunks_exact(3).zip(self.f.chunks_exact(3));
        for ((vn, (vo, f)), (&mi, &wi)) in v.chunks_exact_mut(3).zip(old).zip(m.iter().zip(w)) {
            if mi.is_finite() {
                kinetic += 0.5 * mi * (vo[0] * vo[0] + vo[1] * vo[1] + vo[2] * vo[2]);
            }
            for k in 0..3 {
                vn[k] = if other {
                    vo[k] + h * (f[k] * wi)
                } else {
                    vo[k]
                };
            }
        }
        kinetic
    }

    /// `v = (x - x_prev) / h` for free particles; true when every value of `x` and `v` is
    /// finite (`probe` sums `a * 0` over them: 0 while all are finite, NaN from the first inf
    /// or NaN on).
    fn velocities_from_motion(&self, x: &[f64], v: &mut [f64], w: &[f64], h: f64) -> bool {
        let inv_h = 1.0 / h;
        let mut probe = 0.0;
        let moved = x.chunks_exact(3).zip(self.x_prev.chunks_exact(3));
        for ((v, (x, xp)), &wi) in v.chunks_exact_mut(3).zip(moved).zip(w) {
            let mut zeros = [0.0; 3];
            for k in 0..3 {
                if wi > 0.0 {
                    v[k] = (x[k] - xp[k]) * inv_h;
                }
                zeros[k] = v[k] * 0.0 + x[k] * 0.0;
            }
            probe += (zeros[0] + zeros[1]) + zeros[2];
        }
        probe == 0.0
    }

    /// One Gauss-Seidel pass over the constraints (step 3 of `docs/methods.md`, "XPBD").
    fn pass(&mut self, x: &mut [f64], h: f64) {
        match &self.colour_starts {
            None => self
                .constraints
                .pass_in_order(x, &self.x_prev, &mut self.lambda, h),
            Some(starts) => {
                self.constraints
                    .pass_coloured(starts, x, &self.x_prev, &mut self.lambda, h)
            }
        }
    }

    /// The tether pass, setting the tethers up first from `x_start` at the first step.
    fn tether_pass(&mut self, x_start: &[f64], w: &[f64], x: &mut [f64]) {
        if let TetherState::Pending(slack) = self.tethers {
            self.tethers = TetherState::Ready(Tethers::new(x_start, w, slack));
        }
        if let TetherState::Ready(tethers) = &self.tethers {
            tethers.project(x);
        }
    }
}

impl Stepper for XpbdStepper {
    /// [`step_into`](Stepper::step_into) from `state`, whose buffers change places with a spare
    /// pair (no copy): the new state is written into the spare.
    fn step(
        &mut self,
        system: &System,
        state: &mut State,
        h: f64,
    ) -> Result<StepReport, StepError> {
        // Checked before the exchange too, so that a refused step leaves `state` as it was.
        check_step(system, state, h)?;
        let mut from = std::mem::take(&mut self.spare);
        std::mem::swap(&mut from, state);
        let report = self.step_into(system, &from, state, h);
        self.spare = from;
        report.map(|r| r.report)
    }

    /// One substep from `from` into `to`, with `from`'s kinetic energy summed in the first
    /// update loop and `to`'s finiteness checked in the last (no passes of `simulate`'s own).
    fn step_into(
        &mut self,
        system: &System,
        from: &State,
        to: &mut State,
        h: f64,
    ) -> Result<StepIntoReport, StepError> {
        check_step_into(system, from, to, h)?;
        let particles = system.particles();
        let (m, w) = (particles.masses(), particles.inverse_masses());
        // 1. Every force that is not a spring, once at (x, v, t): v += h F_other / m.
        let other = self.split.has_other_forces(true);
        if other {
            self.f.fill(0.0);
            self.split
                .add_other_forces(system, &from.x, &from.v, from.t, true, &mut self.f);
            self.evals += 1;
        }
        let kinetic = self.kick(from, &mut to.v, (m, w), h, other);
        // 2. Predict: x_prev = x, x += h v for free particles.
        self.x_prev.copy_from_slice(&from.x);
        let start = from.x.chunks_exact(3).zip(to.v.chunks_exact(3));
        for ((xn, (xo, v)), &wi) in to.x.chunks_exact_mut(3).zip(start).zip(w) {
            for k in 0..3 {
                xn[k] = if wi > 0.0 { xo[k] + h * v[k] } else { xo[k] };
            }
        }
        // 3. lambda = 0, then the passes.
        self.lambda.fill(0.0);
        for _ in 0..self.iterations {
            self.pass(&mut to.x, h);
        }
        // 4. Tethers, when on (the pose the first step starts from is their initial pose).
        let x_prev = std::mem::take(&mut self.x_prev);
        self.tether_pass(&x_prev, w, &mut to.x);
        self.x_prev = x_prev;
        // 5. v = (x - x_prev) / h for free particles.
        let finite = self.velocities_from_motion(&to.x, &mut to.v, w, h);
        to.t = from.t + h;
        Ok(StepIntoReport {
            report: StepReport::default(),
            start_kinetic_energy: Some(kinetic),
            end_finite: Some(finite),
        })
    }

    fn stats(&self) -> EvalStats {
        EvalStats {
            force_evals: self.evals,
            ..EvalStats::default()
        }
    }
}
