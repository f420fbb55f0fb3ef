//! The stable dt of a scene: predicted from its fastest mode through each method's region,
//! measured by bisection on the real nonlinear scene with a growth-rate criterion.
use crate::limits::{oscillator_limit, Limit};
use crate::modal::{analyse, ModeAnalysis};
use crate::StabilityError;
use timestep_integrators::{steps_to_cover, Integrator};
use timestep_scenes::Scene;

/// How runs are classified and how far the bisection goes (see docs/stability.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasureOptions {
    /// Horizon in periods of the fastest mode: a run lasts `max(t_end, periods * 2 pi / w_max)`
    /// seconds (default 200). Longer resolves slower growth.
    pub periods: f64,
    /// Most steps of one run (default 400 000); the horizon is cut to fit.
    pub max_steps: usize,
    /// Windows the run is split into for the growth test (default 8).
    pub windows: usize,
    /// Growth between the last two windows that counts as unstable (default 0.05 = 5%).
    pub growth: f64,
    /// Smallest energy gain (fraction of the scene's energy scale) the growth test trusts
    /// (default 0.05); smaller gains are round-off or the bounded energy error of the method.
    pub min_rise: f64,
    /// Relative width `hi / lo - 1` at which bisection stops (default 1e-3 = 0.1%).
    pub rel_width: f64,
    /// Smallest `w_max dt` tried for a method predicted unstable at every dt: unstable there
    /// too is reported 0 (default 1/8; methods with a finite prediction go down to 1/16 of it).
    pub floor_wdt: f64,
    /// Factor by which the bracket is widened from the prediction (default 1.25).
    pub bracket: f64,
    /// Energy rise (in energy scales) that ends a run as unstable for a method with a finite
    /// linear limit (default 1e6). Lower would misjudge bounded but eccentric orbits:
    /// symplectic Euler near `w dt = 2` swings its energy by `(1 + w dt/2) / (1 - w dt/2)`.
    pub blowup: f64,
    /// Energy rise (in energy scales) that makes a run unstable for a method linear theory
    /// calls unconditionally stable, whose failures are nonlinear spikes (default 10, the
    /// divergence rule of `simulate`).
    pub bounded_rise: f64,
    /// Most steps the searches of one [`dt_limits`] call may ask for in total, counted
    /// before any run by [`search_step_bound`] (default 1e9,
    /// [`DEFAULT_MAX_STEPS`](timestep_integrators::DEFAULT_MAX_STEPS)); more is
    /// [`StabilityError::TooManySteps`].
    pub max_search_steps: usize,
}

impl Default for MeasureOptions {
    fn default() -> Self {
        Self {
            periods: 200.0,
            max_steps: 400_000,
            windows: 8,
            growth: 0.05,
            min_rise: 0.05,
            rel_width: 1e-3,
            floor_wdt: 1.0 / 8.0,
            bracket: 1.25,
            blowup: 1e6,
            bounded_rise: timestep_integrators::ENERGY_RISE_FACTOR,
            max_search_steps: timestep_integrators::DEFAULT_MAX_STEPS,
        }
    }
}

/// Why a run was classified unstable.
#[derive(Debug, Clone, PartialEq)]
pub enum Instability {
    /// The state became non-finite.
    NonFinite,
    /// An implicit step failed for good.
    StepFailed(String),
    /// The energy rose above `E0 + 10 * energy_scale`.
    EnergyRise,
    /// The energy above the run's minimum grew by more than `growth` from one window to the next.
    Growth {
        /// `Q_k / Q_(k-1)`.
        ratio: f64,
    },
}

/// The outcome of one classification run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunCheck {
    /// Step (s).
    pub dt: f64,
    /// Steps run (fewer than planned when the run blew up).
    pub steps: usize,
    /// Steps planned (the horizon).
    pub planned: usize,
    /// `None` when stable.
    pub instability: Option<Instability>,
    /// Largest `Q_k / Q_(k-1)` of the growth test (up to the first failing window).
    pub growth_ratio: f64,
}

impl RunCheck {
    /// True when the run was classified stable.
    pub fn stable(&self) -> bool {
        self.instability.is_none()
    }
}

/// Horizon (s) of the classification runs: `max(t_end, periods * 2 pi / w_max)`.
pub fn horizon(scene: &Scene, omega_max: f64, options: &MeasureOptions) -> f64 {
    let periods = if omega_max > 0.0 {
        options.periods * 2.0 * std::f64::consts::PI / omega_max
    } else {
        0.0
    };
    scene.t_end.max(periods)
}

/// Run `method` on `scene` with step `dt` for `horizon` seconds and classify the run;
/// `rise` is the energy rise (in energy scales) that counts as unstable at once.
///
/// The run lasts `ceil(horizon / dt)` steps, at least `4 windows` and at most `max_steps`.
/// Unstable when the state turns non-finite, a step fails, the energy rises above
/// `E0 + rise * energy_scale` (ends the run early), or the energy above the run's
/// minimum so far, `Q_k = max_(n in window k) (E_n - min_(m <= n) E_m)`, grows by more than
/// `growth` from one window to the next and exceeds `min_rise * energy_scale`.
pub fn check_run(
    scene: &Scene,
    method: &dyn Integrator,
    dt: f64,
    horizon: f64,
    rise: f64,
    options: &MeasureOptions,
) -> Result<RunCheck, StabilityError> {
    let system = &scene.system;
    let mut stepper = method.init(system)?;
    let mut state = scene.initial.clone();
    let windows = options.windows.max(2);
    let planned = (requested_steps(horizon, dt, options) as usize)
        .min(options.max_steps)
        .max(4 * windows);
    let e0 = system.total_energy(&state);
    let scale = scene.energy_scale().max(f64::MIN_POSITIVE);
    let window_len = planned.div_ceil(windows);
    // Largest energy gain above the running minimum, per window: a passive system never
    // gains energy, so this stays at round-off (or a bounded oscillation) unless unstable.
    let mut window_max = vec![0.0f64; windows];
    let mut e_min = e0;
    let mut check = RunCheck {
        dt,
        steps: 0,
        planned,
        instability: None,
        growth_ratio: f64::NAN,
    };
    for k in 1..=planned {
        if let Err(e) = stepper.step(system, &mut state, dt) {
            check.instability = Some(Instability::StepFailed(e.to_string()));
            return Ok(check);
        }
        let e = system.total_energy(&state);
        if !state.is_finite() || !e.is_finite() {
            check.instability = Some(Instability::NonFinite);
            return Ok(check);
        }
        check.steps = k;
        if e - e0 > rise * scale {
            check.instability = Some(Instability::EnergyRise);
            return Ok(check);
        }
        e_min = e_min.min(e);
        let w = ((k - 1) / window_len).min(windows - 1);
        window_max[w] = window_max[w].max(e - e_min);
    }
    // Growth anywhere: an instability that saturates (a nonlinear limit cycle) shows up as
    // one window far above the one before it, even if the last windows are flat.
    let mut worst = f64::NAN;
    for k in 1..windows {
        let (prev, cur) = (window_max[k - 1], window_max[k]);
        let ratio = cur / prev;
        if worst.is_nan() || ratio > worst {
            worst = ratio;
        }
        if cur > (1.0 + options.growth) * prev && cur > options.min_rise * scale {
            check.instability = Some(Instability::Growth { ratio });
            break;
        }
    }
    check.growth_ratio = worst;
    Ok(check)
}

/// Steps a classification run of `horizon` seconds at `dt` asks for, before the cap
/// `max_steps`: `ceil(horizon / dt)`, at least 4 per window (so every run gets the same
/// growth test).
fn requested_steps(horizon: f64, dt: f64, options: &MeasureOptions) -> f64 {
    steps_to_cover(horizon, dt)
        .max(1.0)
        .max(4.0 * options.windows.max(2) as f64)
}

/// Where a search starts, how far it may go and how it judges runs.
#[derive(Clone, Copy)]
struct SearchPlan {
    /// Horizon of each run (s).
    horizon: f64,
    /// Smallest dt tried; unstable there is a limit of 0.
    floor: f64,
    /// First dt tried.
    start: f64,
    /// Largest dt tried; stable there is "inf".
    ceiling: f64,
    /// Factor between bracketing runs.
    step: f64,
    /// Energy rise (in energy scales) that ends a run as unstable.
    rise: f64,
}

fn search_plan(
    scene: &Scene,
    predicted: Limit,
    omega_max: f64,
    options: &MeasureOptions,
) -> SearchPlan {
    let t_inf = scene.t_end / 10.0;
    // Below the floor a method counts as unstable at every dt (limit 0): w_max dt = floor_wdt
    // for methods predicted unstable everywhere, else 1/16 of the prediction.
    let floor = match predicted {
        Limit::Finite(p) if p > 0.0 => p / 16.0,
        _ if omega_max > 0.0 => options.floor_wdt / omega_max,
        _ => t_inf * 1e-4,
    };
    // Linear theory says unconditionally stable: any failure is a nonlinear spike, judged by
    // the divergence rule of `simulate`; otherwise bounded orbits may swing the energy far.
    let rise = match predicted {
        Limit::Infinite | Limit::NotApplicable => options.bounded_rise,
        Limit::Finite(_) => options.blowup,
    };
    let finite_prediction = matches!(predicted, Limit::Finite(p) if p > 0.0);
    let start = match predicted {
        Limit::Finite(p) if p > 0.0 => p,
        Limit::Finite(_) if omega_max > 0.0 => 1.0 / omega_max,
        _ => t_inf,
    };
    // Unconditionally stable in theory: "inf" only if a run at t_end / 10 stays bounded.
    // Otherwise search upwards until 100x the start (or t_end / 10) before calling it "inf".
    let ceiling = match predicted {
        Limit::Infinite | Limit::NotApplicable => t_inf,
        _ => (100.0 * start).max(t_inf),
    };
    SearchPlan {
        horizon: horizon(scene, omega_max, options),
        floor,
        start,
        ceiling,
        step: if finite_prediction {
            options.bracket
        } else {
            2.0
        },
        rise,
    }
}

/// Most steps [`measure_limit`] can ask for, counted before any run: its most runs
/// ([`search_run_bound`]) times the steps of a run at the smallest dt it tries, before the
/// per-run cap `max_steps`.
pub fn search_step_bound(
    scene: &Scene,
    predicted: Limit,
    omega_max: f64,
    options: &MeasureOptions,
) -> f64 {
    let p = search_plan(scene, predicted, omega_max, options);
    search_run_bound(scene, predicted, omega_max, options)
        * requested_steps(p.horizon, p.floor.min(p.start), options)
}

/// Most classification runs [`measure_limit`] can make: bracketing up to the ceiling or down
/// to the floor, then bisection to `rel_width`. Each run is at most `options.max_steps`
/// steps, so `runs x max_steps` also bounds the search's work.
pub fn search_run_bound(
    scene: &Scene,
    predicted: Limit,
    omega_max: f64,
    options: &MeasureOptions,
) -> f64 {
    let p = search_plan(scene, predicted, omega_max, options);
    let ln_step = p.step.ln();
    let up = ((p.ceiling / p.start).ln() / ln_step).ceil().max(0.0) + 1.0;
    let down = ((p.start / p.floor).ln() / ln_step).floor().max(0.0) + 1.0;
    // Each bisection halves ln(hi / lo), which starts at most ln(step).
    let bisect = (ln_step / options.rel_width.ln_1p()).log2().ceil().max(0.0);
    1.0 + up.max(down) + bisect
}

/// Smallest non-zero limit [`measure_limit`] can report, known before any run: the floor
/// of its search (a method unstable there is reported 0), or its start when lower.
pub fn smallest_limit(
    scene: &Scene,
    predicted: Limit,
    omega_max: f64,
    options: &MeasureOptions,
) -> f64 {
    let p = search_plan(scene, predicted, omega_max, options);
    p.floor.min(p.start)
}

/// A measured limit and how it was found.
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    /// The limit (s): midpoint of the final bracket, `Infinite` or 0.
    pub limit: Limit,
    /// Largest step found stable (s).
    pub stable_dt: Option<f64>,
    /// Smallest step found unstable, and why.
    pub unstable: Option<(f64, Instability)>,
    /// Classification runs made.
    pub runs: usize,
}

/// Measure the largest stable dt of `method` on `scene` by bisection, starting from the
/// `predicted` limit. `on_run` is called after every classification run.
pub fn measure_limit(
    scene: &Scene,
    method: &dyn Integrator,
    predicted: Limit,
    omega_max: f64,
    options: &MeasureOptions,
    on_run: &(dyn Fn(&str, &RunCheck) + Sync),
) -> Result<Measured, StabilityError> {
    let search = LimitQuestion {
        ceiling: f64::INFINITY,
        enough: &|_, _| false,
    };
    measure_limit_up_to(
        scene, method, predicted, omega_max, &search, options, on_run,
    )
}

/// How much of the limit a caller needs: no dt above `ceiling` (s) is tried, and the
/// bisection stops early once `enough(lo, hi)` holds for its bracket (lo stable, hi not).
pub struct LimitQuestion<'a> {
    /// Largest dt tried (s); stable there gives `Limit::Infinite`, read "stable up to here".
    pub ceiling: f64,
    /// True when the bracket `[lo, hi]` answers the caller (e.g. both ends give the same
    /// substeps per frame); the bisection also stops at `rel_width`.
    pub enough: &'a dyn Fn(f64, f64) -> bool,
}

/// [`measure_limit`] asked `question`: the same runs and bisection, the search's start and
/// ceiling cut to `question.ceiling`, the bisection stopped once `question.enough` holds
/// (what `timestep advise` needs of a method it steps at most once per frame: the substeps).
/// `Measured::stable_dt` is then the largest dt found stable, the safe figure to step at.
pub fn measure_limit_up_to(
    scene: &Scene,
    method: &dyn Integrator,
    predicted: Limit,
    omega_max: f64,
    question: &LimitQuestion,
    options: &MeasureOptions,
    on_run: &(dyn Fn(&str, &RunCheck) + Sync),
) -> Result<Measured, StabilityError> {
    let ceiling = question.ceiling;
    let mut plan = search_plan(scene, predicted, omega_max, options);
    plan.ceiling = plan.ceiling.min(ceiling);
    plan.start = plan.start.min(plan.ceiling);
    plan.floor = plan.floor.min(plan.start);
    let mut search = LimitSearch {
        scene,
        method,
        plan,
        options,
        on_run,
        runs: 0,
        unstable: None,
    };
    // Find a bracket [lo, hi]: lo stable, hi unstable.
    let start = search.plan.start;
    let bracket = if search.test(start)? {
        search.bracket_up()?
    } else {
        search.bracket_down()?
    };
    let (mut lo, mut hi) = match bracket {
        Bracket::Between(lo, hi) => (lo, hi),
        Bracket::StableAtCeiling(stable_dt) => {
            return Ok(search.measured(Limit::Infinite, Some(stable_dt)))
        }
        Bracket::UnstableAtFloor => return Ok(search.measured(Limit::Finite(0.0), None)),
    };
    while hi / lo - 1.0 > options.rel_width && !(question.enough)(lo, hi) {
        let mid = (lo * hi).sqrt();
        if search.test(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(search.measured(Limit::Finite((lo * hi).sqrt()), Some(lo)))
}

/// The search of [`measure_limit`] under way: its runs so far and the smallest unstable dt.
struct LimitSearch<'a> {
    scene: &'a Scene,
    method: &'a dyn Integrator,
    plan: SearchPlan,
    options: &'a MeasureOptions,
    on_run: &'a (dyn Fn(&str, &RunCheck) + Sync),
    runs: usize,
    unstable: Option<(f64, Instability)>,
}

/// Where bracketing ended.
enum Bracket {
    /// Stable at the first dt, unstable at the second.
    Between(f64, f64),
    /// Stable up to the ceiling (this dt): the limit is "inf".
    StableAtCeiling(f64),
    /// Unstable down to the floor: the limit is 0.
    UnstableAtFloor,
}

impl LimitSearch<'_> {
    /// One classification run at `dt`: true when stable.
    fn test(&mut self, dt: f64) -> Result<bool, StabilityError> {
        let (h, rise) = (self.plan.horizon, self.plan.rise);
        let c = check_run(self.scene, self.method, dt, h, rise, self.options)?;
        self.runs += 1;
        (self.on_run)(self.method.info().name, &c);
        match c.instability {
            None => Ok(true),
            Some(why) => {
                if self.unstable.as_ref().map_or(true, |(u, _)| dt < *u) {
                    self.unstable = Some((dt, why));
                }
                Ok(false)
            }
        }
    }

    /// The start was stable: up by `step` to the first unstable dt or the ceiling.
    fn bracket_up(&mut self) -> Result<Bracket, StabilityError> {
        let SearchPlan {
            start,
            ceiling,
            step,
            ..
        } = self.plan;
        if start >= ceiling {
            return Ok(Bracket::StableAtCeiling(start));
        }
        let mut lo = start;
        loop {
            let next = lo * step;
            if next >= ceiling {
                if self.test(ceiling)? {
                    return Ok(Bracket::StableAtCeiling(ceiling));
                }
                return Ok(Bracket::Between(lo, ceiling));
            }
            if self.test(next)? {
                lo = next;
            } else {
                return Ok(Bracket::Between(lo, next));
            }
        }
    }

    /// The start was unstable: down by `step` to the first stable dt or the floor.
    fn bracket_down(&mut self) -> Result<Bracket, StabilityError> {
        let SearchPlan {
            start, floor, step, ..
        } = self.plan;
        let mut hi = start;
        loop {
            let next = hi / step;
            if next < floor {
                if self.test(floor)? {
                    return Ok(Bracket::Between(floor, hi));
                }
                return Ok(Bracket::UnstableAtFloor);
            }
            if self.test(next)? {
                return Ok(Bracket::Between(next, hi));
            }
            hi = next;
        }
    }

    /// The result, with the runs made and the smallest unstable dt seen.
    fn measured(self, limit: Limit, stable_dt: Option<f64>) -> Measured {
        Measured {
            limit,
            stable_dt,
            unstable: self.unstable,
            runs: self.runs,
        }
    }
}

/// The predicted largest stable dt (s) for a mode `(w, zeta)`: the method's limit along that
/// ray of the damped-oscillator plane, divided by `w`.
pub fn predicted_dt(
    method: &dyn Integrator,
    omega: f64,
    zeta: f64,
) -> Result<Limit, StabilityError> {
    if omega <= 0.0 {
        return Ok(Limit::Infinite);
    }
    Ok(oscillator_limit(method, zeta)?.scaled(1.0 / omega))
}

/// Predicted and measured dt limits of one method on a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodDtLimit {
    /// Method name.
    pub method: &'static str,
    /// From the fastest mode of the linearization (s).
    pub dt_predicted: Limit,
    /// By bisection on the nonlinear scene (s).
    pub dt_measured: Limit,
    /// From the Gershgorin bound on `w_max` and its damping ratio (s).
    pub gershgorin_dt: Limit,
    /// `gershgorin_dt / dt_predicted`, when both are finite and positive.
    pub ratio: Option<f64>,
    /// How the measurement went.
    pub measured: Measured,
}

/// The dt limits of a scene for several methods.
#[derive(Debug, Clone, PartialEq)]
pub struct DtLimitReport {
    /// Scene name.
    pub scene: String,
    /// Its fastest mode and what carries it.
    pub analysis: ModeAnalysis,
    /// Horizon (s) of the classification runs.
    pub horizon: f64,
    /// One entry per method, in the order given.
    pub methods: Vec<MethodDtLimit>,
}

/// Predicted and measured dt limits of `method` on `scene`, given its mode analysis.
pub fn method_dt_limit(
    scene: &Scene,
    analysis: &ModeAnalysis,
    method: &dyn Integrator,
    options: &MeasureOptions,
    on_run: &(dyn Fn(&str, &RunCheck) + Sync),
) -> Result<MethodDtLimit, StabilityError> {
    let dt_predicted = predicted_dt(method, analysis.omega_max, analysis.zeta)?;
    let gershgorin_dt = predicted_dt(method, analysis.gershgorin_omega, analysis.gershgorin_zeta)?;
    let ratio = match (gershgorin_dt, dt_predicted) {
        (Limit::Finite(g), Limit::Finite(p)) if p > 0.0 => Some(g / p),
        _ => None,
    };
    let measured = measure_limit(
        scene,
        method,
        dt_predicted,
        analysis.omega_max,
        options,
        on_run,
    )?;
    Ok(MethodDtLimit {
        method: method.info().name,
        dt_predicted,
        dt_measured: measured.limit,
        gershgorin_dt,
        ratio,
        measured,
    })
}

/// Most steps the searches of [`dt_limits`] may take on `scene` (its mode `analysis`) for
/// `methods`, counted before any run: [`search_step_bound`] summed over the methods.
pub fn searches_step_bound(
    scene: &Scene,
    analysis: &ModeAnalysis,
    methods: &[Box<dyn Integrator>],
    options: &MeasureOptions,
) -> Result<f64, StabilityError> {
    let mut steps = 0.0;
    for m in methods {
        let predicted = predicted_dt(m.as_ref(), analysis.omega_max, analysis.zeta)?;
        steps += search_step_bound(scene, predicted, analysis.omega_max, options);
    }
    Ok(steps)
}

/// Predicted and measured dt limits of every method in `methods` on `scene` (in parallel
/// across methods with the `parallel` feature).
pub fn dt_limits(
    scene: &Scene,
    methods: &[Box<dyn Integrator>],
    options: &MeasureOptions,
    on_run: &(dyn Fn(&str, &RunCheck) + Sync),
) -> Result<DtLimitReport, StabilityError> {
    let analysis = analyse(scene)?;
    // The work of every search, counted before the first run.
    let steps = searches_step_bound(scene, &analysis, methods, options)?;
    if steps.is_nan() || steps > options.max_search_steps as f64 {
        return Err(StabilityError::TooManySteps {
            scene: scene.name.clone(),
            methods: methods.len(),
            steps,
            limit: options.max_search_steps,
        });
    }
    #[allow(clippy::borrowed_box)]
    let one =
        |m: &Box<dyn Integrator>| method_dt_limit(scene, &analysis, m.as_ref(), options, on_run);
    #[cfg(feature = "parallel")]
    let results: Vec<_> = {
        use rayon::prelude::*;
        methods.par_iter().map(one).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let results: Vec<_> = methods.iter().map(one).collect();
    Ok(DtLimitReport {
        scene: scene.name.clone(),
        horizon: horizon(scene, analysis.omega_max, options),
        methods: results.into_iter().collect::<Result<_, _>>()?,
        analysis,
    })
}
