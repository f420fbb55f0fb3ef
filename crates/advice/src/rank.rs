//! Ranking: the recommendation first, then the usable losers by cost, then the ones that
//! missed the tolerance, then the unstable ones; and the words for why each loser loses.
use crate::candidate::{Candidate, Verdict};
use std::cmp::Ordering;
use timestep_stability::{Instability, Limit};

/// Order class of a verdict: lower ranks first.
fn class(c: &Candidate) -> u8 {
    match c.verdict {
        Verdict::Recommended => 0,
        Verdict::Costlier | Verdict::TooManySubsteps if c.cost_per_simulated_second.is_some() => 1,
        Verdict::TooDissipative | Verdict::TooInaccurate => 2,
        _ => 3,
    }
}

/// Sort `candidates` (given in registry order) into rank order and number them from 1.
/// Within a class: cheaper first; unmeasured last, in registry order (the sort is stable).
pub fn rank(candidates: &mut [Candidate]) {
    let cost = |c: &Candidate| c.cost_per_simulated_second.unwrap_or(f64::INFINITY);
    candidates.sort_by(|a, b| {
        class(a)
            .cmp(&class(b))
            .then_with(|| cost(a).partial_cmp(&cost(b)).unwrap_or(Ordering::Equal))
    });
    for (i, c) in candidates.iter_mut().enumerate() {
        c.rank = i + 1;
    }
}

/// A limit in words: "inf", "0" or the number of seconds.
pub fn limit_text(limit: Limit) -> String {
    match limit {
        Limit::Finite(0.0) => "0".into(),
        Limit::Finite(v) => format!("{v:.3e} s"),
        Limit::Infinite | Limit::NotApplicable => "inf".into(),
    }
}

/// Why a confirmation run was unstable, in words.
pub fn instability_text(why: &Instability) -> String {
    match why {
        Instability::NonFinite => "the state became non-finite".into(),
        Instability::StepFailed(e) => format!("a step failed ({e})"),
        Instability::EnergyRise => "the energy rose far above its start".into(),
        Instability::Growth { ratio } => {
            format!("the energy gain grew {ratio:.3}x from one window to the next")
        }
    }
}

/// Set the reason, keeping the history of retried substeps written before it.
fn set_why(c: &mut Candidate, text: String) {
    c.why = if c.why.is_empty() {
        text
    } else {
        format!("{text} (earlier: {})", c.why)
    };
}

/// Decide a usable loser against the winner's cost (s per simulated second).
pub fn lose_on_cost(c: &mut Candidate, winner: &Candidate) {
    let (Some(mine), Some(best)) = (
        c.cost_per_simulated_second,
        winner.cost_per_simulated_second,
    ) else {
        return;
    };
    let ratio = mine / best;
    if c.substeps > 1 {
        c.verdict = Verdict::TooManySubsteps;
        let text = format!(
            "needs {} substeps (predicted stable dt {}): {ratio:.2}x the cost of {}",
            c.substeps,
            limit_text(c.stable_dt),
            winner.method
        );
        set_why(c, text);
    } else {
        c.verdict = Verdict::Costlier;
        let stable = match &c.confirmation {
            Some(k) if k.stable => "stable",
            _ => "predicted stable",
        };
        let text = format!(
            "{stable} at the frame dt, but {ratio:.2}x the cost of {}",
            winner.method
        );
        set_why(c, text);
    }
}

/// The words for the winner.
pub fn win(c: &mut Candidate, tolerance: Option<f64>) {
    c.verdict = Verdict::Recommended;
    let confirmed = match &c.confirmation {
        Some(k) if k.stable => format!(", stable over a {}-step check run", k.steps),
        _ => String::new(),
    };
    let accurate = match (&c.accuracy, tolerance) {
        (Some(a), Some(t)) => format!(", error {:.3e} m within {t:.3e} m", a.error),
        _ => String::new(),
    };
    let text = format!(
        "cheapest usable candidate: {:.4e} s per simulated second{confirmed}{accurate}",
        c.cost_per_simulated_second.unwrap_or(f64::NAN)
    );
    set_why(c, text);
}

/// The words for a finalist that missed the tolerance; `check` (m) is the reference's check
/// difference, added to the error before comparing (see `AccuracyCheck::check`), and
/// `radius` the method's amplification `|R|` per step on the undamped fastest mode at its dt.
/// Too dissipative when it damps that mode numerically (`|R| < 1 - 1e-9`) and ended with
/// less energy than the reference; otherwise too inaccurate (phase or order error).
pub fn miss(c: &mut Candidate, tolerance: f64, check: f64, radius: f64) {
    let Some(a) = c.accuracy else { return };
    if a.diverged {
        c.verdict = Verdict::Unstable;
        let text = format!("diverged in the accuracy run at dt {:.3e} s", c.dt);
        set_why(c, text);
        return;
    }
    // Global error ~ dt^order: the substeps that would bring it to the tolerance.
    let needed = (c.substeps as f64 * (a.error / tolerance).powf(1.0 / c.order as f64)).ceil();
    let (verdict, what) = if radius < 1.0 - 1e-9 && a.energy_change < 0.0 {
        (Verdict::TooDissipative, "too dissipative")
    } else {
        (Verdict::TooInaccurate, "too inaccurate")
    };
    c.verdict = verdict;
    let text = format!(
        "{what} for the tolerance: error {:.3e} m (reference check {check:.1e} m) above \
         {tolerance:.3e} m, energy {:+.3e} J against the reference, |R| = {radius:.6} per step \
         on the undamped fastest mode; order {} suggests about {needed} substeps",
        a.error, a.energy_change, c.order
    );
    set_why(c, text);
}
