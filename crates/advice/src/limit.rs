//! The stable dt a candidate's substeps follow: predicted from the scene's fastest mode, or
//! measured on the scene by the search of `timestep dt-limit` (`measure_limit_up_to`).
use crate::advise::{Decided, Pending};
use crate::cache::SceneCache;
use crate::candidate::{substeps_for, Candidate, LimitSource, Verdict};
use crate::rank::limit_text;
use crate::{AdviceError, AdviceOptions};
use timestep_integrators::Integrator;
use timestep_scenes::Scene;
use timestep_stability::{measure_limit_up_to, predicted_dt, Limit, LimitQuestion, ModeAnalysis};

/// The candidates from the spectrum: those decided already (unstable at every dt, or needing
/// more substeps than allowed), and the others at their substeps. A method linear theory calls
/// unconditionally stable gets its limit measured here, before any timing (`confirm` on):
/// its nonlinear limit can be far below the frame (implicit midpoint on cloth-16: 1.2e-2 s);
/// with a tolerance, every method the prediction leaves in the running does.
/// With the `parallel` feature the methods are screened side by side (untimed work; each
/// search is deterministic and the candidates are kept in registry order).
pub(crate) fn screen(
    scene: &Scene,
    methods: &[Box<dyn Integrator>],
    analysis: &ModeAnalysis,
    options: &AdviceOptions,
    cache: &SceneCache,
) -> Result<(Vec<Decided>, Vec<Pending>), AdviceError> {
    let one = |index: usize| screen_one(scene, methods, index, analysis, options, cache);
    #[cfg(feature = "parallel")]
    let screened: Vec<_> = {
        use rayon::prelude::*;
        (0..methods.len()).into_par_iter().map(one).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let screened: Vec<_> = (0..methods.len()).map(one).collect();
    let mut decided = Vec::new();
    let mut pending = Vec::new();
    for result in screened {
        let (in_running, p) = result?;
        if in_running {
            pending.push(p);
        } else {
            decided.push((p.method, p.candidate));
        }
    }
    Ok((decided, pending))
}

/// Method `index` screened: its candidate at the substeps of its predicted limit, or of its
/// measured one (linear theory calls it unconditionally stable, or a tolerance is given and
/// the prediction leaves it in the running), and whether it is still in the running.
fn screen_one(
    scene: &Scene,
    methods: &[Box<dyn Integrator>],
    index: usize,
    analysis: &ModeAnalysis,
    options: &AdviceOptions,
    cache: &SceneCache,
) -> Result<(bool, Pending), AdviceError> {
    let method = methods[index].as_ref();
    let limit = predicted_dt(method, analysis.omega_max, analysis.zeta)?;
    let mut c = Candidate::new(method, 1, options.frame, limit);
    c.registry_index = index;
    let unbounded = matches!(limit, Limit::Infinite | Limit::NotApplicable);
    let in_running = if unbounded && options.confirm {
        measure(scene, method, &mut c, analysis, options, cache)?
    } else {
        let in_running = set_substeps_from(&mut c, limit, analysis, options);
        // With a tolerance nearly every candidate still in the running becomes a finalist,
        // whose limit is measured then: measure them all here, side by side, rather than one
        // by one between timings.
        if in_running && options.confirm && options.tolerance.is_some() {
            measure(scene, method, &mut c, analysis, options, cache)?
        } else {
            in_running
        }
    };
    let p = Pending {
        method: index,
        candidate: c,
        retries: 0,
        checked: false,
    };
    Ok((in_running, p))
}

/// Set the substeps of `c` for `limit`: false when that decides it (unstable at every dt,
/// or more substeps than allowed), its verdict and reason written.
fn set_substeps_from(
    c: &mut Candidate,
    limit: Limit,
    analysis: &ModeAnalysis,
    options: &AdviceOptions,
) -> bool {
    let frame = options.frame;
    let source = c.limit_source().as_str();
    let Some(k) = substeps_for(frame, limit, options.safety) else {
        c.set_substeps(1, frame);
        c.verdict = Verdict::Unstable;
        c.why = match c.limit_source() {
            LimitSource::Predicted => format!(
                "unstable at every dt on the fastest mode (w = {:.4e} rad/s, zeta = {:.4})",
                analysis.omega_max, analysis.zeta
            ),
            LimitSource::Measured => {
                "measured unstable at every dt down to the floor of dt-limit's search".into()
            }
        };
        return false;
    };
    if k > options.max_substeps as f64 {
        c.set_substeps(k as usize, frame);
        c.verdict = Verdict::TooManySubsteps;
        c.why = format!(
            "needs {k} substeps ({source} stable dt {}), more than the {} allowed",
            limit_text(limit),
            options.max_substeps
        );
        return false;
    }
    if k as usize != c.substeps {
        c.set_substeps(k as usize, frame);
    }
    true
}

/// Measure the stable dt of `c` by the search of `timestep dt-limit`, no dt above
/// `frame / safety` tried (a longer step is never used), or read it from the cache (the
/// search is deterministic: the same binary finds the same limit), and set its substeps
/// from it; false when that decides it (see [`set_substeps_from`]).
pub(crate) fn measure(
    scene: &Scene,
    method: &dyn Integrator,
    c: &mut Candidate,
    analysis: &ModeAnalysis,
    options: &AdviceOptions,
    cache: &SceneCache,
) -> Result<bool, AdviceError> {
    let name = method.info().name;
    if let Some(limit) = cache.limit(name, options) {
        c.measured_dt = Some(limit);
        return Ok(set_substeps_from(c, limit, analysis, options));
    }
    let k = |dt: f64| substeps_for(options.frame, Limit::Finite(dt), options.safety);
    let question = LimitQuestion {
        ceiling: options.frame / options.safety,
        enough: &|lo, hi| k(lo) == k(hi),
    };
    let measured = measure_limit_up_to(
        scene,
        method,
        c.stable_dt,
        analysis.omega_max,
        &question,
        &options.measure,
        &|_, _| {},
    )?;
    // Step at the largest dt found stable (the bracket's stable end), not its midpoint.
    let limit = match (measured.limit, measured.stable_dt) {
        (Limit::Finite(_), Some(lo)) => Limit::Finite(lo),
        (limit, _) => limit,
    };
    cache.put_limit(name, options, limit);
    c.measured_dt = Some(limit);
    Ok(set_substeps_from(c, limit, analysis, options))
}
