//! A candidate: one method with a number of substeps per frame, and what became of it.
use timestep_integrators::{Integrator, MethodKind};
use timestep_stability::Limit;

/// Substeps per frame for a predicted stable dt: `ceil(frame / (safety * limit))`, at least 1;
/// `None` when the method is unstable at every dt (limit 0).
pub fn substeps_for(frame: f64, limit: Limit, safety: f64) -> Option<f64> {
    match limit {
        Limit::Finite(l) if l > 0.0 => Some((frame / (safety * l) - 1e-9).ceil().max(1.0)),
        Limit::Finite(_) => None,
        Limit::Infinite | Limit::NotApplicable => Some(1.0),
    }
}

/// Why a candidate won or lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Verdict {
    /// The cheapest candidate that is stable (and within the tolerance, when one is given).
    Recommended,
    /// Stable (and accurate enough, if checked) at one step per frame, but costlier.
    Costlier,
    /// Needs several substeps per frame and is costlier for it, or needs more than the limit.
    TooManySubsteps,
    /// As cheap as the recommendation within the measured noise of the step costs: either
    /// will do (the recommendation is the one earlier in the registry).
    Tie,
    /// Unstable at every dt, or at its dt (and at the retried substeps).
    Unstable,
    /// Misses the tolerance, and ends with less energy than the reference.
    TooDissipative,
    /// Misses the tolerance, and ends with at least the reference's energy.
    TooInaccurate,
}

impl Verdict {
    /// Kebab-case name, as in the CLI's JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Recommended => "recommended",
            Verdict::Costlier => "costlier",
            Verdict::TooManySubsteps => "too-many-substeps",
            Verdict::Tie => "tie",
            Verdict::Unstable => "unstable",
            Verdict::TooDissipative => "too-dissipative",
            Verdict::TooInaccurate => "too-inaccurate",
        }
    }

    /// True for a candidate that could be used (it lost on cost only, or won).
    pub fn usable(self) -> bool {
        matches!(
            self,
            Verdict::Recommended | Verdict::Costlier | Verdict::TooManySubsteps | Verdict::Tie
        )
    }
}

/// The result of a stability confirmation run at the candidate's dt.
#[derive(Debug, Clone, PartialEq)]
pub struct Confirmation {
    /// True when the classification run of `dt-limit` found the run stable.
    pub stable: bool,
    /// Steps of that run.
    pub steps: usize,
    /// Wall time (s) per step of that run, its energy test included (an upper bound on the
    /// step cost; untimed work may have run beside it).
    pub seconds_per_step: f64,
    /// Why it was unstable, when it was.
    pub reason: Option<String>,
}

/// The result of an accuracy run against the reference.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Accuracy {
    /// Max over particles of the position error (m) at the end of the run.
    pub error: f64,
    /// Total energy at the end minus the reference's (J): negative when the method damped.
    pub energy_change: f64,
    /// True when the run diverged (the rule of `timestep run`).
    pub diverged: bool,
    /// True when `error + reference check difference <= tolerance`.
    pub within: bool,
}

/// Where a run's energy went, by the energy ledger (`timestep_integrators::EnergyLedger`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergySplit {
    /// Length of the run (s).
    pub t_end: f64,
    /// Energy the integrator removed (< 0) or injected (> 0) over the run (J).
    pub numerical_j: f64,
    /// Energy the physical damping forces took out over the run (J, >= 0).
    pub damping_j: f64,
}

/// What a whole run at the candidate's dt did: its counted work and (information only) its
/// wall time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunWork {
    /// Length of the run (s of scene time).
    pub t_end: f64,
    /// Wall time (s) of the stepping: measured, so information only, never a ranking key.
    pub seconds: f64,
    /// Newton iterations per step over the run (0 without Newton).
    pub newton_per_step: f64,
}

/// Which stable dt set a candidate's substeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitSource {
    /// The predicted limit from the fastest mode (`predicted_dt`).
    Predicted,
    /// The limit measured on the scene by the search of `timestep dt-limit`.
    Measured,
}

impl LimitSource {
    /// Name in the CLI's JSON: `measured` or `predicted`.
    pub fn as_str(self) -> &'static str {
        match self {
            LimitSource::Predicted => "predicted",
            LimitSource::Measured => "measured",
        }
    }
}

/// One way to step a frame: a method with `substeps` equal steps, and its outcome.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Method CLI name.
    pub method: &'static str,
    /// Explicit, symplectic or implicit.
    pub kind: MethodKind,
    /// Order of accuracy.
    pub order: u32,
    /// Equal steps per frame.
    pub substeps: usize,
    /// Step (s): `frame / substeps`.
    pub dt: f64,
    /// Predicted stable dt (s) from the scene's fastest mode: finite, `Infinite`, or 0.
    pub stable_dt: Limit,
    /// Stable dt (s) measured on the scene by the search of `timestep dt-limit`, its dt cut
    /// at `frame / safety` (`Infinite`: stable up to there); `None` when not measured.
    pub measured_dt: Option<Limit>,
    /// Position of the method in the list advised over (the registry's order).
    pub registry_index: usize,
    /// Calibrated wall time (s) of one step at `dt` on the scene: the least over timed
    /// batches, cached per machine and binary (`None`: not measured).
    pub step_seconds: Option<f64>,
    /// Predicted wall time per simulated second: `step_seconds * substeps / frame`.
    pub cost_per_simulated_second: Option<f64>,
    /// Relative spread of the step-cost samples, `(max - min) / median` (0 for one sample):
    /// information only, the tie rule does not use it.
    pub cost_noise: Option<f64>,
    /// Newton iterations per step in the calibration's timed steps (0 without Newton).
    pub newton_per_step: Option<f64>,
    /// The accuracy (or energy-ledger) run at `dt`, when one was made: counted work and the
    /// measured wall time.
    pub run: Option<RunWork>,
    /// The energy ledger of a run at `dt` (the recommendation, its tie, and with a tolerance
    /// every candidate run against the reference).
    pub energy: Option<EnergySplit>,
    /// The stability confirmation run, when one was made.
    pub confirmation: Option<Confirmation>,
    /// The accuracy run, when one was made.
    pub accuracy: Option<Accuracy>,
    /// 1 for the recommendation, then by verdict and cost.
    pub rank: usize,
    /// Why it won or lost.
    pub verdict: Verdict,
    /// The reason in words, with the numbers.
    pub why: String,
}

impl Candidate {
    /// A candidate for `method` at `substeps` per frame, undecided (verdict set later).
    pub(crate) fn new(method: &dyn Integrator, substeps: usize, frame: f64, limit: Limit) -> Self {
        let info = method.info();
        Self {
            method: info.name,
            kind: info.kind,
            order: info.order,
            substeps,
            dt: frame / substeps as f64,
            stable_dt: limit,
            measured_dt: None,
            registry_index: 0,
            step_seconds: None,
            cost_per_simulated_second: None,
            cost_noise: None,
            newton_per_step: None,
            run: None,
            energy: None,
            confirmation: None,
            accuracy: None,
            rank: 0,
            verdict: Verdict::Unstable,
            why: String::new(),
        }
    }

    /// Set the number of substeps (and the dt) for `frame`; forgets the measurements.
    pub(crate) fn set_substeps(&mut self, substeps: usize, frame: f64) {
        self.substeps = substeps;
        self.dt = frame / substeps as f64;
        self.step_seconds = None;
        self.cost_per_simulated_second = None;
        self.cost_noise = None;
        self.newton_per_step = None;
        self.run = None;
        self.accuracy = None;
        self.energy = None;
    }

    /// Which limit set the substeps: measured once a measurement was made.
    pub fn limit_source(&self) -> LimitSource {
        match self.measured_dt {
            Some(_) => LimitSource::Measured,
            None => LimitSource::Predicted,
        }
    }

    /// The limit the substeps follow: the measured one when there is one, else the predicted.
    pub fn limit_used(&self) -> Limit {
        self.measured_dt.unwrap_or(self.stable_dt)
    }

    /// "symplectic-euler x 40" style label.
    pub fn label(&self) -> String {
        if self.substeps == 1 {
            format!("{} at the frame dt", self.method)
        } else {
            format!("{} with {} substeps", self.method, self.substeps)
        }
    }
}
