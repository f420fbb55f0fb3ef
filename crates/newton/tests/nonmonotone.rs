//! Nonmonotone line search (`NewtonOptions::nonmonotone_memory`, Grippo, Lampariello & Lucidi
//! 1986): an accepted iterate's merit `0.5 |r|^2` stays below the largest of the last `M`
//! merits (Newton iterates only, not the initial guess), the residual may rise in between,
//! memory 1 is the monotone search, and converged solves meet the same tolerances.

use timestep_newton::*;

#[path = "common/double_well.rs"]
mod double_well;
use double_well::DoubleWell;

/// The chain of double wells with the solver's default merit `|r|^2 / 2`.
fn wells(n: usize) -> DoubleWell {
    let mut p = DoubleWell::new(n, None);
    p.potential_merit = false;
    p
}

/// Runs from `start` with memory `m`; returns (converged, report, u).
fn run(n: usize, start: f64, m: usize) -> (bool, NewtonReport, Vec<f64>) {
    let mut p = wells(n);
    let opts = NewtonOptions {
        nonmonotone_memory: m,
        max_iters: 100,
        ..NewtonOptions::default()
    };
    let mut s = NewtonSolver::new(&p, opts).unwrap();
    let mut u: Vec<f64> = (0..n).map(|i| start + 0.05 * i as f64).collect();
    let ok = s.solve(&mut p, &mut u).is_ok();
    (ok, s.report().clone(), u)
}

#[test]
fn accepted_merits_stay_below_the_largest_of_the_last_m() {
    let mut rises = 0;
    for m in [1usize, 2, 4, 8] {
        for start in [0.0, 0.3, 0.5, 2.0, -0.5] {
            let (_, report, _) = run(4, start, m);
            let phi: Vec<f64> = report
                .residual_history
                .iter()
                .map(|r| 0.5 * r * r)
                .collect();
            if report.line_search_failures > 0 {
                continue; // a forced smallest step is exempt
            }
            for k in 1..phi.len() {
                // The current iterate and the last m iterates after the initial guess.
                let window = &phi[k.saturating_sub(m).max(1).min(k - 1)..k];
                let reference = window.iter().cloned().fold(phi[k - 1], f64::max);
                assert!(
                    phi[k] < reference,
                    "m {m} start {start}: phi[{k}] = {} >= {reference}",
                    phi[k]
                );
                if phi[k] > phi[k - 1] {
                    assert!(m > 1, "memory 1 is monotone: start {start}, k {k}");
                    rises += 1;
                }
            }
        }
    }
    assert!(rises > 0, "memory > 1 let the residual rise somewhere");
}

#[test]
fn memory_is_clamped_to_one_and_the_maximum() {
    let bits = |r: (bool, NewtonReport, Vec<f64>)| {
        (
            r.0,
            r.1,
            r.2.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        )
    };
    assert_eq!(bits(run(4, -0.5, 0)), bits(run(4, -0.5, 1)));
    assert_eq!(
        bits(run(4, -0.5, 1000)),
        bits(run(4, -0.5, NONMONOTONE_MAX_MEMORY))
    );
}

#[test]
fn converged_solves_meet_the_same_tolerance() {
    let opts = NewtonOptions::default();
    for m in [1usize, 4] {
        let mut converged = 0;
        for start in [-2.0, -0.5, 0.0, 0.5, 1.0, 2.0, 3.0] {
            let (ok, report, u) = run(4, start, m);
            if !ok {
                continue;
            }
            converged += 1;
            let mut p = wells(4);
            let mut r = vec![0.0; 4];
            p.residual(&u, &mut r);
            let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!(norm <= opts.abs_tol.max(opts.rel_tol * report.initial_residual()));
        }
        assert!(converged >= 1, "m {m}: {converged} converged");
    }
}
