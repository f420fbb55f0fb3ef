//! The advice: candidates from the spectrum, costs measured on the scene, finalists
//! confirmed (stability, and accuracy when a tolerance is given) in order of cost.
use crate::accuracy::{accuracy_t_end, AccuracyCheck};
use crate::candidate::{substeps_for, Accuracy, Candidate, Confirmation, Verdict};
use crate::cost::{step_cost, CostFailure};
use crate::rank::{instability_text, limit_text, lose_on_cost, miss, rank, win};
use crate::{AdviceError, AdviceOptions};
use std::time::Instant;
use timestep_integrators::{registry, Integrator};
use timestep_scenes::Scene;
use timestep_stability::{
    analyse, check_run, horizon, oscillator_radius, predicted_dt, Limit, ModeAnalysis,
    StabilityError,
};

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
    /// Fraction of the predicted stable dt the substeps use.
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

    /// The one recommendation line of `timestep advise`.
    pub fn recommendation_line(&self) -> String {
        match self.recommendation() {
            Some(c) => format!(
                "recommendation: {} ({} step{} of {:.4e} s per {:.4e} s frame; predicted stable dt {}), \
                 predicted {:.4e} s per simulated second",
                c.method,
                c.substeps,
                if c.substeps == 1 { "" } else { "s" },
                c.dt,
                self.frame,
                limit_text(c.stable_dt),
                c.cost_per_simulated_second.unwrap_or(f64::NAN)
            ),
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

/// Advice for `scene` over the registry's fixed-step methods.
pub fn advise(scene: &Scene, options: &AdviceOptions) -> Result<Advice, AdviceError> {
    // The registry holds the fixed-step methods only; the embedded pairs stand apart
    // (`timestep_integrators::embedded_pairs`), and advice is over fixed steps per frame.
    advise_with(scene, &registry(), options)
}

/// A candidate still in the running, and the method it steps with.
struct Pending {
    method: usize,
    candidate: Candidate,
    retries: usize,
    /// Confirmed and checked already; back in line because its check run cost more.
    checked: bool,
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

/// Advice for `scene` over `methods` (adaptive methods are not candidates: pass fixed-step
/// ones). Untimed work first (spectrum, reference), then the step costs one at a time, then
/// the finalists in order of predicted cost until one is stable (and accurate enough).
pub fn advise_with(
    scene: &Scene,
    methods: &[Box<dyn Integrator>],
    options: &AdviceOptions,
) -> Result<Advice, AdviceError> {
    options.validate()?;
    scene.system.validate_state(&scene.initial)?;
    let analysis = analyse(scene)?;
    let (decided, screened) = screen(methods, &analysis, options)?;
    crate::advice_bound(scene, screened.iter().map(|p| &p.candidate), options)?
        .check(&format!("advice for {}", scene.name), options.max_steps)
        .map_err(AdviceError::Precision)?;
    // Untimed: the reference, before any timing.
    let accuracy = match options.tolerance {
        Some(tolerance) => {
            let t_end = accuracy_t_end(scene, options.frame, options.accuracy_t_end);
            Some(AccuracyCheck::new(scene, t_end, tolerance)?)
        }
        None => None,
    };
    let mut selection = Selection {
        scene,
        methods,
        options,
        analysis: &analysis,
        accuracy: accuracy.as_ref(),
        decided,
        pending: Vec::new(),
    };
    // Timed, one at a time: the step cost of every candidate at its dt.
    for p in screened {
        selection.cost_or_decide(p)?;
    }
    let winner = selection.select()?;
    let mut candidates = selection.ranked(winner);
    rank(&mut candidates);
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

/// The candidates from the spectrum alone: those decided already (unstable at every dt, or
/// needing more substeps than allowed), and the others at their predicted substeps.
fn screen(
    methods: &[Box<dyn Integrator>],
    analysis: &ModeAnalysis,
    options: &AdviceOptions,
) -> Result<(Vec<Decided>, Vec<Pending>), AdviceError> {
    let frame = options.frame;
    let mut decided = Vec::new();
    let mut pending = Vec::new();
    for (index, method) in methods.iter().enumerate() {
        let limit = predicted_dt(method.as_ref(), analysis.omega_max, analysis.zeta)?;
        let Some(k) = substeps_for(frame, limit, options.safety) else {
            let mut c = Candidate::new(method.as_ref(), 1, frame, limit);
            c.verdict = Verdict::Unstable;
            c.why = format!(
                "unstable at every dt on the fastest mode (w = {:.4e} rad/s, zeta = {:.4})",
                analysis.omega_max, analysis.zeta
            );
            decided.push((index, c));
            continue;
        };
        if k > options.max_substeps as f64 {
            let mut c = Candidate::new(method.as_ref(), options.max_substeps, frame, limit);
            c.substeps = k as usize;
            c.dt = frame / k;
            c.verdict = Verdict::TooManySubsteps;
            c.why = format!(
                "needs {k} substeps (predicted stable dt {}), more than the {} allowed",
                limit_text(limit),
                options.max_substeps
            );
            decided.push((index, c));
            continue;
        }
        pending.push(Pending {
            method: index,
            candidate: Candidate::new(method.as_ref(), k as usize, frame, limit),
            retries: 0,
            checked: false,
        });
    }
    Ok((decided, pending))
}

/// A candidate decided (or the winner), with the index of its method.
type Decided = (usize, Candidate);

/// The advice's working set: the candidates decided, and those still in the running.
struct Selection<'a> {
    scene: &'a Scene,
    methods: &'a [Box<dyn Integrator>],
    options: &'a AdviceOptions,
    analysis: &'a ModeAnalysis,
    accuracy: Option<&'a AccuracyCheck>,
    decided: Vec<Decided>,
    /// Costed candidates still in the running.
    pending: Vec<Pending>,
}

/// What confirming a finalist decided.
enum Finalist {
    /// It won.
    Wins(Decided),
    /// It was decided, retried or re-costed: choose the cheapest again.
    Next,
}

impl Selection<'_> {
    /// Measure the step cost of `p`: back in the running, or decided unstable when a step failed.
    fn cost_or_decide(&mut self, mut p: Pending) -> Result<(), AdviceError> {
        let method = self.methods[p.method].as_ref();
        match measure_cost(self.scene, method, &mut p.candidate, self.options)? {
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

    /// Finalists in order of predicted cost until one is usable.
    fn select(&mut self) -> Result<Option<Decided>, AdviceError> {
        while let Some(i) = self.cheapest() {
            if self.pending[i].checked {
                // Confirmed and within the tolerance already, and still the cheapest at its
                // corrected cost.
                return Ok(Some(self.win(i)));
            }
            if let Finalist::Wins(winner) = self.confirm_finalist(i)? {
                return Ok(Some(winner));
            }
        }
        Ok(None)
    }

    /// Remove pending candidate `i` as the winner.
    fn win(&mut self, i: usize) -> Decided {
        let p = self.pending.swap_remove(i);
        let mut c = p.candidate;
        win(&mut c, self.options.tolerance);
        (p.method, c)
    }

    /// Confirm pending candidate `i` (stability, and accuracy when a tolerance is given).
    fn confirm_finalist(&mut self, i: usize) -> Result<Finalist, AdviceError> {
        let (scene, analysis, options) = (self.scene, self.analysis, self.options);
        let method = self.methods[self.pending[i].method].as_ref();
        let accuracy = self.accuracy;
        let (confirmation, checked) = {
            let c = &self.pending[i].candidate;
            both(
                || confirm(scene, method, c, analysis, options),
                || match accuracy {
                    Some(check) => check.check(scene, method, c.dt).map(Some),
                    None => Ok(None),
                },
            )
        };
        let confirmation = confirmation?;
        let checked: Option<Accuracy> = checked?;
        let p = &mut self.pending[i];
        let stable = confirmation.as_ref().map_or(true, |k| k.stable);
        p.candidate.confirmation = confirmation;
        if !stable {
            self.retry_or_reject(i)?;
            return Ok(Finalist::Next);
        }
        p.candidate.accuracy = checked;
        if let (Some(a), Some(check)) = (checked, accuracy) {
            if !a.within {
                self.reject_inaccurate(i, check)?;
                return Ok(Finalist::Next);
            }
        }
        if self.recost(i) {
            return Ok(Finalist::Next);
        }
        Ok(Finalist::Wins(self.win(i)))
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

    /// A check run far costlier per step than the sampled steps: take its cost instead (and
    /// let the cheapest candidate win at its corrected cost); true when candidate `i` was
    /// re-costed. Only Newton methods (those with a linear-solver choice): every other
    /// method's step costs the same all run, and one unrepeated timed run would only add noise.
    fn recost(&mut self, i: usize) -> bool {
        let p = &mut self.pending[i];
        let newton = self.methods[p.method].linear_solver().is_some();
        let (Some(k), Some(step), true) =
            (&p.candidate.confirmation, p.candidate.step_seconds, newton)
        else {
            return false;
        };
        if k.seconds_per_step > COST_RECHECK_FACTOR * step {
            p.candidate.step_seconds = Some(k.seconds_per_step);
            p.candidate.cost_per_simulated_second = Some(k.seconds_per_step / p.candidate.dt);
            let text = format!(
                "its {}-step check run took {:.3e} s per step, {:.1}x the sampled steps: \
                 costed at the check run",
                k.steps,
                k.seconds_per_step,
                k.seconds_per_step / step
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

    /// Every candidate in registry order: the decided ones, the winner, and the rest of the
    /// pending ones as losing on cost to the winner.
    fn ranked(mut self, winner: Option<Decided>) -> Vec<Candidate> {
        if let Some((_, w)) = &winner {
            for p in self.pending.drain(..) {
                let mut c = p.candidate;
                lose_on_cost(&mut c, w);
                self.decided.push((p.method, c));
            }
        }
        self.decided.extend(winner);
        self.decided.sort_by_key(|(index, _)| *index);
        self.decided.into_iter().map(|(_, c)| c).collect()
    }
}

/// Measure the step cost of `c`; `Err(())` when a step failed (the candidate is then decided
/// unstable, its reason written).
fn measure_cost(
    scene: &Scene,
    method: &dyn Integrator,
    c: &mut Candidate,
    options: &AdviceOptions,
) -> Result<Result<(), ()>, AdviceError> {
    match step_cost(scene, method, c.dt, &options.cost)? {
        Ok(seconds) => {
            c.step_seconds = Some(seconds);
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

/// One classification run of `dt-limit` at the candidate's dt (`None` when confirmation is off).
fn confirm(
    scene: &Scene,
    method: &dyn Integrator,
    c: &Candidate,
    analysis: &ModeAnalysis,
    options: &AdviceOptions,
) -> Result<Option<Confirmation>, StabilityError> {
    if !options.confirm {
        return Ok(None);
    }
    let m = &options.measure;
    // As dt-limit judges: bounded energy swings are allowed far above E0 for a method with a
    // finite linear limit, a rise over 10 energy scales is enough for the others.
    let rise = match c.stable_dt {
        Limit::Finite(_) => m.blowup,
        Limit::Infinite | Limit::NotApplicable => m.bounded_rise,
    };
    let h = horizon(scene, analysis.omega_max, m);
    let start = Instant::now();
    let run = check_run(scene, method, c.dt, h, rise, m)?;
    let seconds = start.elapsed().as_secs_f64();
    Ok(Some(Confirmation {
        stable: run.stable(),
        steps: run.steps,
        seconds_per_step: seconds / run.steps.max(1) as f64,
        reason: run.instability.as_ref().map(instability_text),
    }))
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
