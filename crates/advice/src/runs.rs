//! A candidate's deterministic runs (the stability check, the accuracy run, the energy
//! ledger), read from the cache when an earlier run of the same binary made them: their
//! results are the same bits every time, so only the first advice pays for them.
use crate::accuracy::{ledger_run, AccuracyCheck};
use crate::advise::Pending;
use crate::cache::{hex, unhex, SceneCache};
use crate::candidate::{Accuracy, Candidate, Confirmation, EnergySplit, RunWork};
use crate::rank::instability_text;
use crate::AdviceOptions;
use std::time::Instant;
use timestep_integrators::Integrator;
use timestep_precision::PrecisionError;
use timestep_scenes::Scene;
use timestep_stability::{check_run, horizon, Limit, ModeAnalysis, StabilityError};

/// Fields of an energy split and a run's work, for the cache.
fn ledger_fields(split: &EnergySplit, work: &RunWork) -> Vec<String> {
    [
        split.t_end,
        split.numerical_j,
        split.damping_j,
        work.t_end,
        work.seconds,
        work.newton_per_step,
    ]
    .iter()
    .map(|&v| hex(v))
    .collect()
}

/// The energy split and the run's work from [`ledger_fields`] starting at `f[at]`.
fn from_ledger_fields(f: &[String], at: usize) -> Option<(EnergySplit, RunWork)> {
    let v = |i: usize| f.get(at + i).and_then(|x| unhex(x));
    Some((
        EnergySplit {
            t_end: v(0)?,
            numerical_j: v(1)?,
            damping_j: v(2)?,
        },
        RunWork {
            t_end: v(3)?,
            seconds: v(4)?,
            newton_per_step: v(5)?,
        },
    ))
}

/// `check.check` of `method` at `dt`, or its cached result.
pub(crate) fn accuracy_run(
    cache: &SceneCache,
    check: &AccuracyCheck,
    scene: &Scene,
    method: &dyn Integrator,
    dt: f64,
) -> Result<(Accuracy, EnergySplit, RunWork), PrecisionError> {
    let name = method.info().name;
    let parts = [name, &hex(dt), &hex(check.t_end), &hex(check.tolerance)];
    let cached = cache.run("accuracy", &parts).and_then(|f| {
        let v = |i: usize| f.get(i).and_then(|x| unhex(x));
        let accuracy = Accuracy {
            error: v(0)?,
            energy_change: v(1)?,
            diverged: v(2)? != 0.0,
            within: v(3)? != 0.0,
        };
        let (split, work) = from_ledger_fields(&f, 4)?;
        Some((accuracy, split, work))
    });
    if let Some(hit) = cached {
        return Ok(hit);
    }
    let (a, split, work) = check.check(scene, method, dt)?;
    let flag = |b: bool| hex(f64::from(u8::from(b)));
    let mut fields = vec![
        hex(a.error),
        hex(a.energy_change),
        flag(a.diverged),
        flag(a.within),
    ];
    fields.extend(ledger_fields(&split, &work));
    cache.put_run("accuracy", &parts, &fields);
    Ok((a, split, work))
}

/// A run's accuracy, energy split and work.
type AccuracyResult = Result<(Accuracy, EnergySplit, RunWork), PrecisionError>;

/// [`accuracy_run`] of every `pending` candidate at its dt (untimed, so side by side with the
/// `parallel` feature), each at its method's index of `methods`.
pub(crate) fn accuracy_runs(
    cache: &SceneCache,
    check: &AccuracyCheck,
    scene: &Scene,
    methods: &[Box<dyn Integrator>],
    pending: &[Pending],
) -> Vec<Option<AccuracyResult>> {
    let run = |p: &Pending| {
        let method = methods[p.method].as_ref();
        (
            p.method,
            accuracy_run(cache, check, scene, method, p.candidate.dt),
        )
    };
    #[cfg(feature = "parallel")]
    let runs: Vec<_> = {
        use rayon::prelude::*;
        pending.par_iter().map(run).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let runs: Vec<_> = pending.iter().map(run).collect();
    let mut by_method: Vec<_> = methods.iter().map(|_| None).collect();
    for (method, result) in runs {
        by_method[method] = Some(result);
    }
    by_method
}

/// The energy-ledger run of `method` at `dt` to `t_end`, or its cached result.
pub(crate) fn ledger(
    cache: &SceneCache,
    scene: &Scene,
    method: &dyn Integrator,
    dt: f64,
    t_end: f64,
) -> Result<(EnergySplit, RunWork), PrecisionError> {
    let name = method.info().name;
    let parts = [name, &hex(dt), &hex(t_end)];
    if let Some(hit) = cache
        .run("ledger", &parts)
        .and_then(|f| from_ledger_fields(&f, 0))
    {
        return Ok(hit);
    }
    let (_, _, split, work) = ledger_run(scene, method, dt, t_end)?;
    cache.put_run("ledger", &parts, &ledger_fields(&split, &work));
    Ok((split, work))
}

/// One classification run of `dt-limit` at the candidate's dt (`None` when confirmation is
/// off), or its cached result.
pub(crate) fn confirm(
    cache: &SceneCache,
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
    let parts = [c.method, &hex(c.dt), &hex(rise), &format!("{m:?}")];
    let cached = cache.run("confirm", &parts).and_then(|f| {
        let reason = f.get(3).filter(|r| r.as_str() != "-");
        Some(Confirmation {
            stable: unhex(f.first()?)? != 0.0,
            steps: unhex(f.get(1)?)? as usize,
            seconds_per_step: unhex(f.get(2)?)?,
            reason: reason.map(|r| r.replace('\u{1f}', " ")),
        })
    });
    if cached.is_some() {
        return Ok(cached);
    }
    let h = horizon(scene, analysis.omega_max, m);
    let start = Instant::now();
    let run = check_run(scene, method, c.dt, h, rise, m)?;
    let seconds = start.elapsed().as_secs_f64();
    let k = Confirmation {
        stable: run.stable(),
        steps: run.steps,
        seconds_per_step: seconds / run.steps.max(1) as f64,
        reason: run.instability.as_ref().map(instability_text),
    };
    let reason = k
        .reason
        .as_ref()
        .map_or("-".into(), |r| r.replace(' ', "\u{1f}"));
    let fields = [
        hex(f64::from(u8::from(k.stable))),
        hex(k.steps as f64),
        hex(k.seconds_per_step),
        reason,
    ];
    cache.put_run("confirm", &parts, &fields);
    Ok(Some(k))
}
