//! The energy ledger: each step's change of total energy split into the work of the physical
//! damping forces and the rest, the integrator's numerical dissipation or injection.
//!
//! Fed from the states a run observes: [`EnergyLedger::observe`] from the `observe` callback
//! of [`simulate`](crate::simulate) computes everything itself (a pass over the forces for
//! the energy, one over the dampers for the power); [`EnergyLedger::observe_with`] from the
//! callback of [`simulate_observed`](crate::simulate_observed) takes the energy and, where
//! the stepper summed it with its forces, the damping power, and computes only what is
//! missing. Formulas and their orders: `docs/report.md`, "Energy ledger".
use timestep_model::{JacobianSink, Matrix3, State, System, Wrt};

/// The rule that integrates the damping power `P = F_damp . v` over one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quadrature {
    /// `h/2 (P0 + P1)`: error O(h^3) per step, for methods of order <= 2.
    Trapezoid,
    /// Endpoint Hermite `h/2 (P0 + P1) + h^2/12 (P0' - P1')`: error O(h^5) per step, for
    /// methods of order 3 and 4.
    Hermite,
}

impl Quadrature {
    /// The rule whose order matches a method of order `order`.
    pub fn for_order(order: u32) -> Self {
        if order <= 2 {
            Quadrature::Trapezoid
        } else {
            Quadrature::Hermite
        }
    }

    /// Global order of the rule (2 or 4).
    pub fn order(self) -> u32 {
        match self {
            Quadrature::Trapezoid => 2,
            Quadrature::Hermite => 4,
        }
    }
}

/// One step of the ledger (J): `energy_change = physical_work + numerical_change`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LedgerStep {
    /// Time at the end of the step (s).
    pub t: f64,
    /// Length of the step (s).
    pub dt: f64,
    /// Total energy after the step (J).
    pub energy: f64,
    /// Change of total energy over the step (J).
    pub energy_change: f64,
    /// Work of the damping forces over the step (J, <= 0 for passive damping).
    pub physical_work: f64,
    /// The rest: energy the integrator removed (< 0) or injected (> 0) (J).
    pub numerical_change: f64,
}

/// Energy, damping power and its time derivative at one observed state.
#[derive(Debug, Clone, Copy)]
struct Sample {
    t: f64,
    energy: f64,
    power: f64,
    power_rate: f64,
}

/// Accumulates the ledger over a run; buffers are sized once, `observe` allocates nothing.
#[derive(Debug, Clone)]
pub struct EnergyLedger {
    quadrature: Quadrature,
    /// Indices of the velocity-dependent (damping) forces in `system.force_list()`.
    damping: Vec<usize>,
    force: Vec<f64>,
    accel: Vec<f64>,
    force_rate: Vec<f64>,
    last: Option<Sample>,
    physical_work: f64,
    numerical_change: f64,
    steps: usize,
}

/// Accumulates `J_x u + J_v w` block by block, without assembling the Jacobian.
struct DirectionalDerivative<'a> {
    along_x: &'a [f64],
    along_v: &'a [f64],
    out: &'a mut [f64],
}

impl JacobianSink for DirectionalDerivative<'_> {
    fn add_block(&mut self, wrt: Wrt, i: usize, j: usize, block: &Matrix3<f64>) {
        let dir = match wrt {
            Wrt::Position => self.along_x,
            Wrt::Velocity => self.along_v,
        };
        for a in 0..3 {
            let mut s = 0.0;
            for b in 0..3 {
                s += block[(a, b)] * dir[3 * j + b];
            }
            self.out[3 * i + a] += s;
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl EnergyLedger {
    /// A ledger for `system` integrated with `quadrature`.
    pub fn new(system: &System, quadrature: Quadrature) -> Self {
        let damping = system
            .force_list()
            .iter()
            .enumerate()
            .filter(|(_, f)| f.depends_on_velocity())
            .map(|(k, _)| k)
            .collect();
        let dof = system.dof();
        Self {
            quadrature,
            damping,
            force: vec![0.0; dof],
            accel: vec![0.0; dof],
            force_rate: vec![0.0; dof],
            last: None,
            physical_work: 0.0,
            numerical_change: 0.0,
            steps: 0,
        }
    }

    /// A ledger whose quadrature matches a method of order `order`.
    pub fn for_order(system: &System, order: u32) -> Self {
        Self::new(system, Quadrature::for_order(order))
    }

    /// The quadrature rule in use.
    pub fn quadrature(&self) -> Quadrature {
        self.quadrature
    }

    /// Damping power `P = F_damp . v` (W) at `state`.
    pub fn damping_power(&mut self, system: &System, state: &State) -> f64 {
        self.damping_force(system, state);
        dot(&self.force, &state.v)
    }

    fn damping_force(&mut self, system: &System, state: &State) {
        self.force.fill(0.0);
        let snapshot = system.snapshot(state);
        let forces = system.force_list();
        for &k in &self.damping {
            forces[k].add_damping_forces(&snapshot, &mut self.force);
        }
    }

    fn sample(
        &mut self,
        system: &System,
        state: &State,
        energy: f64,
        known_power: Option<f64>,
    ) -> Sample {
        if self.damping.is_empty() {
            return Sample {
                t: state.t,
                energy,
                power: 0.0,
                power_rate: 0.0,
            };
        }
        let hermite = self.quadrature == Quadrature::Hermite;
        let power = match known_power {
            // The trapezoid needs nothing else: no pass over the dampers.
            Some(p) if !hermite => p,
            // The Hermite term needs the damping force itself (in `F_damp . a`).
            _ => self.damping_power(system, state),
        };
        let mut power_rate = 0.0;
        if hermite {
            // dP/dt = (dF/dt) . v + F . a with dF/dt = J_x v + J_v a (the damping forces
            // do not depend on t), a = M^-1 F_total.
            system.accelerations_at(&state.x, &state.v, state.t, &mut self.accel);
            self.force_rate.fill(0.0);
            let snapshot = system.snapshot(state);
            let mut sink = DirectionalDerivative {
                along_x: &state.v,
                along_v: &self.accel,
                out: &mut self.force_rate,
            };
            let forces = system.force_list();
            for &k in &self.damping {
                forces[k].add_damping_jacobian(&snapshot, &mut sink);
            }
            power_rate = dot(&self.force_rate, &state.v) + dot(&self.force, &self.accel);
        }
        Sample {
            t: state.t,
            energy,
            power,
            power_rate,
        }
    }

    /// Record the next observed state (the first call records the initial state and returns
    /// `None`); returns the split of the step that led to it.
    pub fn observe(&mut self, system: &System, state: &State) -> Option<LedgerStep> {
        let energy = system.total_energy(state);
        self.observe_with(system, state, energy, None)
    }

    /// [`observe`](Self::observe) with what the run already knows of `state`: its total
    /// `energy` (J, as `System::total_energy` gives it) and, when known, its damping power
    /// `P = F_damp . v` (W, e.g. [`ObservedEnergy`](crate::ObservedEnergy)`::damping_power`). Only
    /// what is missing is computed: nothing for a trapezoid ledger given the power, the
    /// power (a pass over the dampers) when it is `None`, and for the Hermite rule its
    /// `dP/dt` term (a force evaluation and the dampers' Jacobian) in any case.
    pub fn observe_with(
        &mut self,
        system: &System,
        state: &State,
        energy: f64,
        damping_power: Option<f64>,
    ) -> Option<LedgerStep> {
        let now = self.sample(system, state, energy, damping_power);
        let before = self.last.replace(now)?;
        let h = now.t - before.t;
        let mut work = 0.5 * h * (before.power + now.power);
        if self.quadrature == Quadrature::Hermite {
            work += h * h / 12.0 * (before.power_rate - now.power_rate);
        }
        let change = now.energy - before.energy;
        let numerical = change - work;
        self.physical_work += work;
        self.numerical_change += numerical;
        self.steps += 1;
        Some(LedgerStep {
            t: now.t,
            dt: h,
            energy: now.energy,
            energy_change: change,
            physical_work: work,
            numerical_change: numerical,
        })
    }

    /// Energy taken out by the damping forces so far (J): `-sum(physical_work)`, >= 0 for
    /// passive damping.
    pub fn physical_loss(&self) -> f64 {
        -self.physical_work
    }

    /// Energy change not explained by the damping forces so far (J).
    pub fn numerical_change(&self) -> f64 {
        self.numerical_change
    }

    /// Steps recorded.
    pub fn steps(&self) -> usize {
        self.steps
    }
}
