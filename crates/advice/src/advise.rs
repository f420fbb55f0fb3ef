//! The advice: candidates from the spectrum, costs measured on the scene, finalists
//! confirmed (stability, and accuracy when a tolerance is given) in order of cost.
use crate::accuracy::{accuracy_t_end, AccuracyCheck};
use crate::cache::{Calibration, SceneCache};
use crate::candidate::{Accuracy, Candidate, EnergySplit, RunWork, Verdict};
use crate::cost::{step_cost, CostFailure};
use crate::limit::{measure, screen};
use crate::rank::{
    limit_text, limit_used_text, lose_on_cost, miss, rank, tie_noise, win, within_noise,
};
use crate::runs::{accuracy_run, accuracy_runs, confirm, ledger};
use crate::{AdviceError, AdviceOptions};
use timestep_integrators::{embedded_pairs, registry, Integrator};
use timestep_scenes::Scene;
use timestep_stability::{analyse, oscillator_radius, ModeAnalysis};

/// How many limiting springs the advice names.
pub const NAMED_SPRINGS: usize = 5;

/// Advice for stepping one frame of a scene: every candidate, ranked.
#[derive(Debug, Clone)]
pub struct Advice {
    /// Scene name.
    pub scene: String,
    /// Frame time (s).
    pub frame: f64,
    /// Tolerance (m), when one was given.
    pub tolerance: Option<f64>,
    /// Fraction of the stable dt (measured, or predicted) the substeps use.
    pub safety: f64,
    /// The scene's fastest mode, its damping ratio and what carries it.
    pub analysis: ModeAnalysis,
    /// The springs with the largest share of the fastest mode (indices into `Scene::springs`).
    pub limiting_springs: Vec<usize>,
    /// The reference and run length of the accuracy check, when a tolerance was given.
    pub accuracy: Option<AccuracyCheck>,
    /// Every candidate in rank order; the first is the recommendation when its verdict is
    /// [`Verdict::Recommended`].
    pub candidates: Vec<Candidate>,
}

impl Advice {
    /// The recommended candidate; `None` when no candidate is stable (and within the tolerance).
    pub fn recommendation(&self) -> Option<&Candidate> {
        self.candidates
            .first()
            .filter(|c| c.verdict == Verdict::Recommended)
    }

    /// The candidates tied with the recommendation (verdict [`Verdict::Tie`]), cheapest first;
    /// empty when there is no tie.
    pub fn ties(&self) -> Vec<&Candidate> {
        if self.recommendation().is_none() {
            return Vec::new();
        }
        let tied = self.candidates.iter().filter(|c| c.verdict == Verdict::Tie);
        tied.collect()
    }

    /// The one recommendation line of `timestep advise`.
    pub fn recommendation_line(&self) -> String {
        match self.recommendation() {
            Some(c) => {
                let ties = self.ties();
                let tie = match ties.last() {
                    Some(last) => {
                        let noise = ties.iter().map(|t| tie_noise(c, t)).fold(0.0, f64::max);
                        let others: Vec<&str> = ties.iter().map(|t| t.method).collect();
                        format!(
                            "tie between {}{} and {} (within {:.0}% of the calibrated \
                             cost): ",
                            c.method,
                            others[..others.len() - 1]
                                .iter()
                                .map(|m| format!(", {m}"))
                                .collect::<String>(),
                            last.method,
                            100.0 * noise
                        )
                    }
                    None => String::new(),
                };
                format!(
                    "recommendation: {tie}{} ({} step{} of {:.4e} s per {:.4e} s frame; {} stable \
                     dt {}), predicted {:.4e} s per simulated second{}",
                    c.method,
                    c.substeps,
                    if c.substeps == 1 { "" } else { "s" },
                    c.dt,
                    self.frame,
                    c.limit_source().as_str(),
                    limit_used_text(c),
                    c.cost_per_simulated_second.unwrap_or(f64::NAN),
                    energy_text(c.energy)
                )
            }
            None => match self.tolerance {
                Some(t) => format!(
                    "recommendation: none; no candidate is stable within {t:.3e} m at these \
                     substeps (see each candidate's suggested substeps)"
                ),
                None => "recommendation: none; no candidate is stable at this frame".into(),
            },
        }
    }
}

/// "; the integrator changed the energy by X J where the damping took Y J over T s".
fn energy_text(energy: Option<EnergySplit>) -> String {
    match energy {
        Some(e) => format!(
            "; over {} s the integrator changed the energy by {:+.3e} J where the damping took \
             {:.3e} J",
            e.t_end, e.numerical_j, e.damping_j
        ),
        None => String::new(),
    }
}

/// Advice for `scene` over every method of the registry and the embedded pairs (`bs3`,
/// `dopri5`, `tsit5`), the pairs stepped like the others at a fixed number of substeps per
/// frame with their higher-order weights (error control does not fit a fixed frame).
pub fn advise(scene: &Scene, options: &AdviceOptions) -> Result<Advice, AdviceError> {
    let mut methods = registry();
    for pair in embedded_pairs() {
        methods.push(Box::new(pair));
    }
    advise_with(scene, &methods, options)
}

/// A candidate still in the running, and the method it steps with.
pub(crate) struct Pending {
    pub(crate) method: usize,
    pub(crate) candidate: Candidate,
    pub(crate) retries: usize,
    /// Confirmed and checked already; back in line because its check run cost more.
    pub(crate) checked: bool,
}

/// A Newton method's confirmation run whose time per step exceeds this multiple of the
/// measured step cost replaces that cost: the first steps did not represent the run (its
/// iterations or retries grew; on the stiff-spring cloth at 1/60 s BDF2's check run took 2.1x,
/// backward Euler's 1.5x the sampled steps). The run's energy test costs about one force
/// evaluation per step, nothing beside a Newton step's factorizations.
pub const COST_RECHECK_FACTOR: f64 = 1.5;

/// Run `a` and `b`, side by side with the `parallel` feature (untimed work only).
fn both<A: Send, B: Send>(a: impl FnOnce() -> A + Send, b: impl FnOnce() -> B + Send) -> (A, B) {
    #[cfg(feature = "parallel")]
    {
        rayon::join(a, b)
    }
    #[cfg(not(feature = "parallel"))]
    {
        (a(), b())
    }
}

/// Advice for `scene` over `methods`, each stepped at a fixed number of substeps per frame.
/// Untimed work first (spectrum, then side by side the measured limits of the methods
/// predicted "inf" and the reference),
/// then the step costs one at a time, then the finalists in order of predicted cost until one
/// is stable (and accurate enough) and a runner-up, then (with a tolerance) the accuracy of
/// the rest, the ranking with its tie rule, and the energy ledger of the recommendation.
pub fn advise_with(
    scene: &Scene,
    methods: &[Box<dyn Integrator>],
    options: &AdviceOptions,
) -> Result<Advice, AdviceError> {
    options.validate()?;
    scene.system.validate_state(&scene.initial)?;
    let analysis = analyse(scene)?;
    // The work, bounded before any run (the limit searches of `screen` included).
    crate::advice_bound(scene, methods, &analysis, options)?
        .check(&format!("advice for {}", scene.name), options.max_steps)
        .map_err(AdviceError::Precision)?;
    let cache = SceneCache::new(scene, options);
    // Untimed, before any timing and side by side: the limit searches and the reference.
    let (screened, accuracy) = both(
        || screen(scene, methods, &analysis, options, &cache),
        || reference_check(scene, options, &cache),
    );
    let (decided, screened) = screened?;
    let accuracy = accuracy?;
    let mut selection = Selection {
        scene,
        methods,
        options,
        analysis: &analysis,
        accuracy: accuracy.as_ref(),
        cache: &cache,
        decided,
        pending: Vec::new(),
    };
    // Timed, one at a time: the step cost of every candidate at its dt.
    for p in screened {
        selection.cost_or_decide(p)?;
    }
    let winner = selection.select()?;
    // The next cheapest are checked like the winner while they cost within its noise, and
    // one beyond, so that a tie names only usable candidates (the tie rule is `rank`'s).
    let mut followers = Vec::new();
    if let Some((_, w)) = &winner {
        while let Some(next) = selection.select()? {
            let within = within_noise(w, &next.1);
            followers.push(next);
            if !within {
                break;
            }
        }
    }
    if let Some(check) = &accuracy {
        selection.check_the_rest(check)?;
    }
    let mut candidates = selection.ranked(winner, followers);
    rank(&mut candidates);
    let t_end = accuracy_t_end(scene, options.frame, options.accuracy_t_end);
    for c in &mut candidates {
        let shown = matches!(c.verdict, Verdict::Recommended | Verdict::Tie);
        if shown && c.energy.is_none() {
            let method = methods[c.registry_index].as_ref();
            c.energy = Some(ledger(&cache, scene, method, c.dt, t_end)?.0);
        }
    }
    Ok(Advice {
        scene: scene.name.clone(),
        frame: options.frame,
        tolerance: options.tolerance,
        safety: options.safety,
        limiting_springs: analysis.limiting_springs(NAMED_SPRINGS),
        analysis,
        accuracy,
        candidates,
    })
}

/// With a tolerance, the accuracy check against the reference (made or read from the cache),
/// refused when the reference does not resolve the tolerance; `None` without one.
fn reference_check(
    scene: &Scene,
    options: &AdviceOptions,
    cache: &SceneCache,
) -> Result<Option<AccuracyCheck>, AdviceError> {
    let Some(tolerance) = options.tolerance else {
        return Ok(None);
    };
    let t_end = accuracy_t_end(scene, options.frame, options.accuracy_t_end);
    let dir = cache.reference_dir();
    let check = AccuracyCheck::new(scene, t_end, tolerance, dir.as_deref())?;
    check.resolves()?;
    Ok(Some(check))
}

/// A candidate decided (or the winner), with the index of its method.
pub(crate) type Decided = (usize, Candidate);

/// The advice's working set: the candidates decided, and those still in the running.
struct Selection<'a> {
    scene: &'a Scene,
    methods: &'a [Box<dyn Integrator>],
    options: &'a AdviceOptions,
    analysis: &'a ModeAnalysis,
    accuracy: Option<&'a AccuracyCheck>,
    cache: &'a SceneCache,
    decided: Vec<Decided>,
    /// Costed candidates still in the running.
    pending: Vec<Pending>,
}

/// What confirming a finalist decided.
enum Finalist {
    /// It won.
    Wins(Box<Decided>),
    /// It was decided, retried or re-costed: choose the cheapest again.
    Next,
}

impl Selection<'_> {
    /// Measure the step cost of `p`: back in the running, or decided unstable when a step failed.
    fn cost_or_decide(&mut self, mut p: Pending) -> Result<(), AdviceError> {
        let method = self.methods[p.method].as_ref();
        let (scene, options, cache) = (self.scene, self.options, self.cache);
        match measure_cost(scene, method, &mut p.candidate, options, cache)? {
            Ok(()) => self.pending.push(p),
            Err(()) => self.decided.push((p.method, p.candidate)),
        }
        Ok(())
    }

    /// The pending candidate of least predicted cost (ties: registry order).
    fn cheapest(&self) -> Option<usize> {
        let cost = |p: &Pending| {
            p.candidate
                .cost_per_simulated_second
                .unwrap_or(f64::INFINITY)
        };
        let pending = &self.pending;
        (0..pending.len()).min_by(|&a, &b| {
            cost(&pending[a])
                .total_cmp(&cost(&pending[b]))
                .then(pending[a].method.cmp(&pending[b].method))
        })
    }

    /// Finalists in order of predicted cost until one is usable (measured, confirmed and
    /// within the tolerance), removed from the running; its verdict is not written yet.
    fn select(&mut self) -> Result<Option<Decided>, AdviceError> {
        while let Some(i) = self.cheapest() {
            if self.pending[i].checked {
                // Confirmed and within the tolerance already, and still the cheapest at its
                // corrected cost.
                return Ok(Some(self.take(i)));
            }
            if let Finalist::Wins(winner) = self.confirm_finalist(i)? {
                return Ok(Some(*winner));
            }
        }
        Ok(None)
    }

    /// Remove pending candidate `i` from the running.
    fn take(&mut self, i: usize) -> Decided {
        let p = self.pending.swap_remove(i);
        (p.method, p.candidate)
    }

    /// Measure the limit of pending candidate `i` if not done yet: true when that moved it
    /// (decided, or re-costed at new substeps), so the cheapest must be chosen again.
    fn measure_finalist(&mut self, i: usize) -> Result<bool, AdviceError> {
        let p = &mut self.pending[i];
        if !self.options.confirm || p.candidate.measured_dt.is_some() {
            return Ok(false);
        }
        let method = self.methods[p.method].as_ref();
        let substeps = p.candidate.substeps;
        let (scene, analysis, options) = (self.scene, self.analysis, self.options);
        let in_running = measure(
            scene,
            method,
            &mut p.candidate,
            analysis,
            options,
            self.cache,
        )?;
        if !in_running {
            let p = self.pending.swap_remove(i);
            self.decided.push((p.method, p.candidate));
            return Ok(true);
        }
        if p.candidate.substeps != substeps {
            let p = self.pending.swap_remove(i);
            self.cost_or_decide(p)?;
            return Ok(true);
        }
        Ok(false)
    }

    /// With a tolerance: run every candidate still in the running against the reference, so
    /// that none is ranked usable without a measured error; those that miss are decided so.
    /// The accuracy runs are untimed: with the `parallel` feature they run side by side, and
    /// their results are taken in the order of the loop below.
    fn check_the_rest(&mut self, check: &AccuracyCheck) -> Result<(), AdviceError> {
        let (cache, scene, methods) = (self.cache, self.scene, self.methods);
        let mut by_method = accuracy_runs(cache, check, scene, methods, &self.pending);
        let mut i = 0;
        while i < self.pending.len() {
            let p = &mut self.pending[i];
            let result = by_method[p.method]
                .take()
                .expect("a run per pending candidate");
            let (a, split, work) = result?;
            p.candidate.accuracy = Some(a);
            p.candidate.energy = Some(split);
            p.candidate.run = Some(work);
            if a.within {
                i += 1;
            } else {
                self.reject_inaccurate(i, check)?;
            }
        }
        Ok(())
    }

    /// Confirm pending candidate `i` (stability, and accuracy when a tolerance is given).
    fn confirm_finalist(&mut self, i: usize) -> Result<Finalist, AdviceError> {
        if self.measure_finalist(i)? {
            return Ok(Finalist::Next);
        }
        let (scene, analysis, options) = (self.scene, self.analysis, self.options);
        let method = self.methods[self.pending[i].method].as_ref();
        let accuracy = self.accuracy;
        let newton = method.linear_solver().is_some();
        let cache = self.cache;
        let (confirmation, checked) = {
            let c = &self.pending[i].candidate;
            both(
                || confirm(cache, scene, method, c, analysis, options),
                || run_at_dt(cache, scene, method, c.dt, accuracy, newton, options),
            )
        };
        let confirmation = confirmation?;
        let (checked, split, work) = checked?;
        let p = &mut self.pending[i];
        p.candidate.run = work;
        let stable = confirmation.as_ref().map_or(true, |k| k.stable);
        p.candidate.confirmation = confirmation;
        if !stable {
            self.retry_or_reject(i)?;
            return Ok(Finalist::Next);
        }
        p.candidate.accuracy = checked;
        p.candidate.energy = split;
        if let (Some(a), Some(check)) = (checked, accuracy) {
            if !a.within {
                self.reject_inaccurate(i, check)?;
                return Ok(Finalist::Next);
            }
        }
        if self.recost(i) {
            return Ok(Finalist::Next);
        }
        Ok(Finalist::Wins(Box::new(self.take(i))))
    }

    /// Candidate `i` was unstable: retry at twice the substeps while retries and substeps
    /// allow, else decide it unstable.
    fn retry_or_reject(&mut self, i: usize) -> Result<(), AdviceError> {
        let p = &mut self.pending[i];
        let doubled = 2 * p.candidate.substeps;
        if p.retries < self.options.retries && doubled <= self.options.max_substeps {
            p.retries += 1;
            let reason = unstable_reason(&p.candidate);
            p.candidate.set_substeps(doubled, self.options.frame);
            p.candidate.why = reason;
            let p = self.pending.swap_remove(i);
            return self.cost_or_decide(p);
        }
        let p = self.pending.swap_remove(i);
        let mut c = p.candidate;
        c.verdict = Verdict::Unstable;
        c.why = unstable_reason(&c);
        self.decided.push((p.method, c));
        Ok(())
    }

    /// Candidate `i` was stable but outside the tolerance: decide it so.
    fn reject_inaccurate(&mut self, i: usize, check: &AccuracyCheck) -> Result<(), AdviceError> {
        let p = self.pending.swap_remove(i);
        let method = self.methods[p.method].as_ref();
        let mut c = p.candidate;
        let radius = oscillator_radius(method, self.analysis.omega_max * c.dt, 0.0)?;
        miss(
            &mut c,
            check.tolerance,
            check.reference.check_difference,
            radius,
        );
        self.decided.push((p.method, c));
        Ok(())
    }

    /// A whole run that counted far more Newton iterations per step than the calibrated
    /// steps: scale the cost by the ratio (and let the cheapest candidate win at its
    /// corrected cost); true when candidate `i` was re-costed. Counted, not timed, so a rerun
    /// makes the same correction. Only Newton methods (those with a linear-solver choice):
    /// every other method's step does the same work all run.
    fn recost(&mut self, i: usize) -> bool {
        let p = &mut self.pending[i];
        let (Some(run), Some(step), Some(sampled)) = (
            p.candidate.run,
            p.candidate.step_seconds,
            p.candidate.newton_per_step,
        ) else {
            return false;
        };
        if sampled > 0.0 && run.newton_per_step > COST_RECHECK_FACTOR * sampled {
            let ratio = run.newton_per_step / sampled;
            p.candidate.step_seconds = Some(step * ratio);
            p.candidate.cost_per_simulated_second = Some(step * ratio / p.candidate.dt);
            let text = format!(
                "its run to {} s took {:.3} Newton iterations per step, {ratio:.2}x the \
                 calibrated steps' {sampled:.3}: costed at the run's iterations",
                run.t_end, run.newton_per_step
            );
            p.candidate.why = if p.candidate.why.is_empty() {
                text
            } else {
                format!("{}; {text}", p.candidate.why)
            };
            p.checked = true;
            return true;
        }
        false
    }

    /// Every candidate in registry order: the decided ones, the winner, and the checked
    /// followers and the rest of the pending ones as losing on cost to the winner.
    fn ranked(mut self, winner: Option<Decided>, followers: Vec<Decided>) -> Vec<Candidate> {
        let Some((index, mut w)) = winner else {
            self.decided.extend(followers);
            return self.into_registry_order();
        };
        win(&mut w, self.options.tolerance);
        let rest = self.pending.drain(..).map(|p| (p.method, p.candidate));
        for (method, mut c) in followers.into_iter().chain(rest) {
            lose_on_cost(&mut c, &w);
            self.decided.push((method, c));
        }
        self.decided.push((index, w));
        self.into_registry_order()
    }

    /// The decided candidates in registry order.
    fn into_registry_order(mut self) -> Vec<Candidate> {
        self.decided.sort_by_key(|(index, _)| *index);
        self.decided.into_iter().map(|(_, c)| c).collect()
    }
}

/// The run beside a finalist's confirmation: the accuracy run with a tolerance, else for a
/// Newton method an energy-ledger run (its counted iterations re-check the cost).
#[allow(clippy::type_complexity)]
fn run_at_dt(
    cache: &SceneCache,
    scene: &Scene,
    method: &dyn Integrator,
    dt: f64,
    accuracy: Option<&AccuracyCheck>,
    newton: bool,
    options: &AdviceOptions,
) -> Result<(Option<Accuracy>, Option<EnergySplit>, Option<RunWork>), AdviceError> {
    if let Some(check) = accuracy {
        let (a, split, work) = accuracy_run(cache, check, scene, method, dt)?;
        return Ok((Some(a), Some(split), Some(work)));
    }
    if newton && options.confirm {
        let t_end = accuracy_t_end(scene, options.frame, options.accuracy_t_end);
        let (split, work) = ledger(cache, scene, method, dt, t_end)?;
        return Ok((None, Some(split), Some(work)));
    }
    Ok((None, None, None))
}

/// The calibrated step cost of `c`: from the cache, else measured (and kept); `Err(())` when
/// a step failed (the candidate is then decided unstable, its reason written).
fn measure_cost(
    scene: &Scene,
    method: &dyn Integrator,
    c: &mut Candidate,
    options: &AdviceOptions,
    cache: &SceneCache,
) -> Result<Result<(), ()>, AdviceError> {
    let name = method.info().name;
    let measured = match cache.cost(name, c.dt, &options.cost) {
        Some(cached) => Ok(cached),
        None => step_cost(scene, method, c.dt, &options.cost)?.map(|cost| {
            let calibration = Calibration {
                seconds: cost.seconds,
                noise: cost.noise,
                newton_per_step: cost.newton_per_step,
            };
            cache.put_cost(name, c.dt, &options.cost, &calibration);
            calibration
        }),
    };
    match measured {
        Ok(cost) => {
            let seconds = cost.seconds;
            c.step_seconds = Some(seconds);
            c.cost_noise = Some(cost.noise);
            c.newton_per_step = Some(cost.newton_per_step);
            // substeps / frame steps per simulated second: step_seconds / dt.
            c.cost_per_simulated_second = Some(seconds / c.dt);
            Ok(Ok(()))
        }
        Err(failure) => {
            c.verdict = Verdict::Unstable;
            let text = match failure {
                CostFailure::Step(e) => format!("a step at dt {:.3e} s failed: {e}", c.dt),
                CostFailure::NonFinite => format!(
                    "the state became non-finite within a few steps at dt {:.3e} s",
                    c.dt
                ),
            };
            c.why = if c.why.is_empty() {
                text
            } else {
                format!("{}; {text}", c.why)
            };
            Ok(Err(()))
        }
    }
}

/// Why the candidate's confirmation run failed, in words (kept in `why` across retries).
fn unstable_reason(c: &Candidate) -> String {
    let reason = c
        .confirmation
        .as_ref()
        .and_then(|k| k.reason.clone())
        .unwrap_or_else(|| "unstable".into());
    let before = if c.why.is_empty() {
        String::new()
    } else {
        format!("{}; ", c.why)
    };
    format!(
        "{before}unstable at {} substep{} (dt {:.3e} s, predicted stable dt {}): {reason}",
        c.substeps,
        if c.substeps == 1 { "" } else { "s" },
        c.dt,
        limit_text(c.stable_dt)
    )
}
