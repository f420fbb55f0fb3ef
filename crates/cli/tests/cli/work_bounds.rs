//! Work bounds of the composed commands (issue 23): `work-precision`, `advise` and `report`
//! bound their steps before the first one and refuse more than `--max-steps`, naming the
//! work, its largest part and the flag, before writing anything. Each runs as a child
//! process killed after 10 s, so a missing bound fails the test instead of hanging it.
use crate::util::{temp_dir, timestep_within, Run};
use std::time::Duration;

/// Every refusal comes before any work: well within this.
const LIMIT: Duration = Duration::from_secs(10);

/// Run `args`, expecting exit code 2, one stderr line with every needle, and no stdout.
fn refused(args: &[&str], needles: &[&str]) -> Run {
    let run = timestep_within(LIMIT, args);
    run.fails_with(needles);
    assert_eq!(run.stdout(), "", "nothing printed before the refusal");
    run
}

#[test]
fn work_precision_to_an_absurd_t_end_is_refused_before_any_run() {
    let dir = temp_dir("work-bound-work-precision");
    let out = dir.join("out");
    // rk4's reference alone may take 10 runs from dt = 2^-10 s down to 2^-19 s, 1000 s
    // each: each run under the per-run limit, all of them over it (minutes of work).
    refused(
        &[
            "work-precision",
            "--scene",
            "oscillator",
            "--t-end",
            "1e3",
            "--out",
            out.to_str().unwrap(),
        ],
        // The message docs/errors.md (row 53) lists.
        &["error: work-precision of oscillator may take up to 1479953665 steps, more than --max-steps 1000000000 (the most: the rk4 reference to t_end = 1000 s, up to 1047552000 steps); lower --t-end or raise --max-steps\n"],
    );
    assert!(!out.exists(), "--out was created before the refusal");
}

#[test]
fn advice_at_an_absurd_frame_is_refused_before_any_run() {
    // A 1e-7 s frame checked against the tolerance: every finalist's accuracy runs are 1e8
    // steps of 100 ns to t = 10 s, and twice and four times that when retried.
    refused(
        &[
            "advise",
            "--scene",
            "oscillator",
            "--frame",
            "1e-7",
            "--tolerance",
            "1e-3",
        ],
        // The message docs/errors.md (row 54) lists.
        &["error: advice for oscillator may take up to 2400019313078 steps, more than --max-steps 1000000000 (the most: the accuracy and energy runs of tsit5 (from dt = 9.999999999999999e-11 s to t = 10 s), up to 200000000002 steps); use a longer --frame, a larger --tolerance or raise --max-steps\n"],
    );
    // The frame-budget table counts its runs too: 120 frames of the rk4 reference x512
    // (61440 steps) and of every candidate, plus each candidate's 6-frame probe: 126 frames
    // of the standard candidates' 1415 steps a frame (symplectic Euler 620, xpbd 318 in each
    // order, 45 with more passes, 100 with tethers, 14 for the one-step methods).
    refused(
        &["advise", "--scene", "cloth-6", "--budget-ms", "1", "--max-steps", "1000"],
        &["error: frame budget of cloth-6 may take up to 239730 steps, more than --max-steps 1000 (the most: the rk4 reference x512, up to 61440 steps); raise --max-steps\n"],
    );
}

#[test]
fn a_report_over_max_steps_is_refused_before_its_directory_is_made() {
    let dir = temp_dir("work-bound-report");
    let out = dir.join("report");
    refused(
        &[
            "report",
            "--quick",
            "--max-steps",
            "1e6",
            "--out",
            out.to_str().unwrap(),
        ],
        // The message docs/errors.md (row 55) lists.
        &["error: the quick report may take up to 54780340 steps, more than --max-steps 1000000 (the most: stable dt of chain-8, up to 17184417 steps); raise --max-steps\n"],
    );
    assert!(!out.exists(), "--out was created before the refusal");
}
