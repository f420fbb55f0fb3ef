//! Ranking: the recommendation first, then the usable losers by cost, then the ones that
//! missed the tolerance, then the unstable ones; and the words for why each loser loses.
use crate::candidate::{Candidate, LimitSource, Verdict};
use std::cmp::Ordering;
use timestep_stability::{Instability, Limit};

/// Order class of a verdict: lower ranks first.
fn class(c: &Candidate) -> u8 {
    match c.verdict {
        Verdict::Recommended => 0,
        Verdict::Costlier | Verdict::TooManySubsteps | Verdict::Tie
            if c.cost_per_simulated_second.is_some() =>
        {
            1
        }
        Verdict::TooDissipative | Verdict::TooInaccurate => 2,
        _ => 3,
    }
}

/// Sort `candidates` into rank order and number them from 1. Within a class: cheaper first;
/// unmeasured last, in registry order. Then the tie rule: the usable losers that cost within
/// [`tie_noise`] of the recommendation (in cost order, up to the first that does not) tie
/// with it; the one of the group earliest in the registry is recommended and the others'
/// verdict is [`Verdict::Tie`], so near-equal costs do not flip the recommendation from run
/// to run.
pub fn rank(candidates: &mut [Candidate]) {
    let cost = |c: &Candidate| c.cost_per_simulated_second.unwrap_or(f64::INFINITY);
    candidates.sort_by(|a, b| {
        class(a)
            .cmp(&class(b))
            .then_with(|| cost(a).partial_cmp(&cost(b)).unwrap_or(Ordering::Equal))
            .then(a.registry_index.cmp(&b.registry_index))
    });
    tie(candidates);
    for (i, c) in candidates.iter_mut().enumerate() {
        c.rank = i + 1;
    }
}

/// Relative cost difference below which two candidates are a tie (10%): the calibrated
/// costs are deterministic once cached, but a fresh calibration on another day or load can
/// move a cost by a few percent (issue 22: 1-9% between runs on cloth-16), so candidates
/// this close are named together rather than ranked by chance.
pub const MIN_COST_NOISE: f64 = 0.1;

/// The relative cost difference below which `a` and `b` are a tie: [`MIN_COST_NOISE`] of the
/// cheaper one's calibrated cost. The samples' spread (`cost_noise`) no longer widens it:
/// it moves with the load from run to run and made the tie move with it (issue 28).
pub fn tie_noise(_a: &Candidate, _b: &Candidate) -> f64 {
    MIN_COST_NOISE
}

/// True when `c` costs within the noise of the cheaper candidate `best`.
pub fn within_noise(best: &Candidate, c: &Candidate) -> bool {
    match (best.cost_per_simulated_second, c.cost_per_simulated_second) {
        (Some(a), Some(b)) => b / a - 1.0 <= tie_noise(best, c),
        _ => false,
    }
}

/// True when `c`, a usable loser, costs within the noise of the recommendation `best`.
fn ties_with(best: &Candidate, c: &Candidate) -> bool {
    matches!(c.verdict, Verdict::Costlier | Verdict::TooManySubsteps) && within_noise(best, c)
}

/// The tie rule on sorted `candidates` (see [`rank`]).
fn tie(candidates: &mut [Candidate]) {
    let Some(best) = candidates.first() else {
        return;
    };
    if best.verdict != Verdict::Recommended {
        return;
    }
    let group = 1 + candidates[1..]
        .iter()
        .take_while(|c| ties_with(best, c))
        .count();
    if group == 1 {
        return;
    }
    let cheapest = best.cost_per_simulated_second.unwrap_or(f64::NAN);
    let noise = (1..group)
        .map(|i| tie_noise(&candidates[0], &candidates[i]))
        .fold(0.0, f64::max);
    let lead = (0..group)
        .min_by_key(|&i| candidates[i].registry_index)
        .unwrap_or(0);
    candidates[..=lead].rotate_right(1);
    let names = |skip: usize| {
        candidates[..group]
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != skip)
            .map(|(_, c)| c.label())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let texts: Vec<String> = (0..group)
        .map(|i| {
            let c = &candidates[i];
            let mine = c.cost_per_simulated_second.unwrap_or(f64::NAN);
            let role = if i == 0 {
                "recommended as the earliest of them in the registry"
            } else {
                "either will do"
            };
            format!(
                "tie with {}: {mine:.4e} s per simulated second, {:.2}x the cheapest, within \
                 {:.0}% of its calibrated cost; {role}",
                names(i),
                mine / cheapest,
                100.0 * noise
            )
        })
        .collect();
    for (i, (c, text)) in candidates.iter_mut().zip(texts).enumerate() {
        c.verdict = if i == 0 {
            Verdict::Recommended
        } else {
            Verdict::Tie
        };
        c.why = text;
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

/// The limit a candidate's substeps follow, in words: a measured "inf" is "stable up to" the
/// longest step the advice tries.
pub fn limit_used_text(c: &Candidate) -> String {
    match c.measured_dt {
        Some(Limit::Infinite | Limit::NotApplicable) => "inf (up to frame / safety)".into(),
        Some(l) => limit_text(l),
        None => limit_text(c.stable_dt),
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
            "needs {} substeps ({} stable dt {}): {ratio:.2}x the cost of {}",
            c.substeps,
            c.limit_source().as_str(),
            limit_used_text(c),
            winner.method
        );
        set_why(c, text);
    } else {
        c.verdict = Verdict::Costlier;
        let stable = match (&c.confirmation, c.limit_source()) {
            (Some(k), _) if k.stable => "stable",
            (_, LimitSource::Measured) => "measured stable",
            (_, LimitSource::Predicted) => "predicted stable",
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

#[cfg(test)]
mod tests {
    use super::{lose_on_cost, rank, win, MIN_COST_NOISE};
    use crate::candidate::{Candidate, Verdict};
    use timestep_integrators::by_name;
    use timestep_stability::Limit;

    /// A stable candidate of `method` at `substeps` per 1/60 s frame costing `cost` s per
    /// simulated second with sample spread `noise`, at registry position `index`.
    fn costed(method: &str, index: usize, substeps: usize, cost: f64, noise: f64) -> Candidate {
        let m = by_name(method).unwrap();
        let mut c = Candidate::new(m.as_ref(), substeps, 1.0 / 60.0, Limit::Infinite);
        c.registry_index = index;
        c.cost_per_simulated_second = Some(cost);
        c.step_seconds = Some(cost * c.dt);
        c.cost_noise = Some(noise);
        c
    }

    /// The candidates as `advise` hands them to `rank`: registry order, the cheapest the
    /// winner, the others losing on cost to it.
    fn ranked(mut list: Vec<Candidate>) -> Vec<Candidate> {
        let best = (0..list.len())
            .min_by(|&a, &b| {
                let cost = |i: usize| list[i].cost_per_simulated_second.unwrap();
                cost(a).total_cmp(&cost(b))
            })
            .unwrap();
        win(&mut list[best], None);
        let winner = list[best].clone();
        for (i, c) in list.iter_mut().enumerate() {
            if i != best {
                lose_on_cost(c, &winner);
            }
        }
        rank(&mut list);
        list
    }

    #[test]
    fn two_costs_within_the_noise_are_a_tie_named_the_same_way_whichever_was_cheaper() {
        // Issue 22: three runs on cloth-16 gave 1.01-1.09x between linearized backward Euler
        // (registry 7) and symplectic Euler x 40 (registry 1), and flipped the winner.
        for (se_cost, lbe_cost) in [(1.00, 1.05), (1.05, 1.00), (1.00, 1.09), (1.09, 1.00)] {
            let list = ranked(vec![
                costed("symplectic-euler", 1, 40, se_cost, 0.02),
                costed("rk4", 4, 23, 2.0, 0.02),
                costed("linearized-backward-euler", 7, 1, lbe_cost, 0.02),
            ]);
            let verdicts: Vec<_> = list.iter().map(|c| (c.method, c.verdict)).collect();
            assert_eq!(
                verdicts,
                [
                    ("symplectic-euler", Verdict::Recommended),
                    ("linearized-backward-euler", Verdict::Tie),
                    ("rk4", Verdict::TooManySubsteps),
                ],
                "costs {se_cost} and {lbe_cost}"
            );
            assert!(list[0]
                .why
                .starts_with("tie with linearized-backward-euler"));
            assert!(list[1].why.starts_with("tie with symplectic-euler"));
            assert_eq!(list.iter().map(|c| c.rank).collect::<Vec<_>>(), [1, 2, 3]);
        }
    }

    #[test]
    fn every_candidate_within_the_noise_of_the_cheapest_ties_and_the_earliest_leads() {
        // XPBD x 10 cheapest, velocity Verlet x 38 and symplectic Euler x 40 within 10% of
        // it in either order; rk4 x 23 beyond.
        for (vv_cost, se_cost) in [(1.05, 1.08), (1.08, 1.05)] {
            let list = ranked(vec![
                costed("symplectic-euler", 1, 40, se_cost, 0.4),
                costed("rk4", 4, 23, 1.11, 0.4),
                costed("velocity-verlet", 5, 38, vv_cost, 0.4),
                costed("xpbd", 10, 10, 1.0, 0.05),
            ]);
            let verdicts: Vec<_> = list.iter().map(|c| (c.method, c.verdict)).collect();
            assert_eq!(verdicts[0], ("symplectic-euler", Verdict::Recommended));
            assert_eq!(verdicts[3], ("rk4", Verdict::TooManySubsteps));
            let mut tied: Vec<_> = verdicts[1..3].to_vec();
            tied.sort_by_key(|(m, _)| *m);
            assert_eq!(
                tied,
                [("velocity-verlet", Verdict::Tie), ("xpbd", Verdict::Tie)],
                "{verdicts:?}"
            );
            assert!(list[0].why.contains("xpbd") && list[0].why.contains("velocity-verlet"));
        }
    }

    #[test]
    fn a_difference_beyond_ten_percent_is_no_tie_however_the_samples_spread() {
        // 1.3x apart is no tie with a 5% sample spread, nor with 40% (issue 28: the spread
        // moves with the load, and a tie widened by it moved with it).
        let apart = ranked(vec![
            costed("symplectic-euler", 1, 40, 1.3, 0.05),
            costed("linearized-backward-euler", 7, 1, 1.0, 0.05),
        ]);
        assert_eq!(apart[0].method, "linearized-backward-euler");
        assert_eq!(apart[0].verdict, Verdict::Recommended);
        assert_eq!(apart[1].verdict, Verdict::TooManySubsteps);
        let noisy = ranked(vec![
            costed("symplectic-euler", 1, 40, 1.3, 0.4),
            costed("linearized-backward-euler", 7, 1, 1.0, 0.05),
        ]);
        assert_eq!(noisy[0].method, "linearized-backward-euler");
        assert_eq!(noisy[1].verdict, Verdict::TooManySubsteps);
        // Just above the floor with no spread: told apart.
        let floor = ranked(vec![
            costed("symplectic-euler", 1, 40, 1.0 + MIN_COST_NOISE + 1e-6, 0.0),
            costed("linearized-backward-euler", 7, 1, 1.0, 0.0),
        ]);
        assert_eq!(floor[1].verdict, Verdict::TooManySubsteps);
    }
}
