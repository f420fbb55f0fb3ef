//! The frame-budget table: for a scene at a fixed frame rate, what each method does within a
//! CPU budget per frame, judged by measures that survive a folding cloth (docs/benchmarks.md,
//! "Frame budget").
use crate::error::{PrecisionError, RunFailure};
use crate::run::run_scene;
use serde::{Deserialize, Serialize};
use timestep_charts::number_format::readable;
use timestep_integrators::{
    by_name_configured, Acceleration, ConstraintOrder, Integrator, MethodSettings, Observation,
    Schedule, DEFAULT_MAX_STEPS,
};
use timestep_model::Spring;
use timestep_scenes::Scene;

/// Frames per second of the table.
pub const FRAME_RATE: f64 = 60.0;

/// Time (s) at which the position error is measured.
pub const ERROR_TIME: f64 = 0.5;

/// Length (s) of every run: the kinetic energy is averaged over its second half.
pub const RUN_TIME: f64 = 2.0;

/// Reference steps per frame: RK4 at 1/30720 s.
pub const REFERENCE_STEPS_PER_FRAME: usize = 512;

/// Frames of the probe run each candidate takes before its full run.
pub const PROBE_FRAMES: usize = 6;

/// A candidate whose probe costs more than this many times the largest budget per frame stops
/// there: it fits no budget, and its full run would only cost time (its error stays unknown).
pub const STOP_FACTOR: f64 = 64.0;

/// CPU budgets (ms per frame) of the standard table.
pub const BUDGETS_MS: [f64; 3] = [1.0, 4.0, 16.0];

/// One configuration to measure: a method with its options and its steps per frame.
pub struct BudgetCandidate {
    /// Label, e.g. `xpbd x10` or `projective-dynamics lbfgs 20 it`.
    pub label: String,
    /// The method, set up with its options.
    pub method: Box<dyn Integrator>,
    /// Steps per frame (substeps).
    pub steps_per_frame: usize,
}

/// What one run measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BudgetEntry {
    /// Label of the candidate.
    pub label: String,
    /// Method name.
    pub method: String,
    /// Steps per frame.
    pub steps_per_frame: usize,
    /// Iterations per step (XPBD, projective dynamics).
    pub iterations: Option<usize>,
    /// Projective dynamics' acceleration.
    pub accelerate: Option<String>,
    /// XPBD's tether slack; `None` without tethers and for other methods.
    #[serde(default)]
    pub tethers: Option<f64>,
    /// XPBD's constraint order (`scene` or `coloured`); `None` for other methods.
    #[serde(default)]
    pub order: Option<String>,
    /// CPU time of stepping per frame (ms), mean over the frames run: the process's CPU time
    /// (every thread the run uses) where the platform gives it, else wall time.
    pub ms_per_frame: f64,
    /// Wall time of stepping per frame (ms), mean over the frames run, at [`threads`](Self::threads).
    #[serde(default)]
    pub wall_ms_per_frame: f64,
    /// Threads of the rayon pool the run stepped in (kernels split their work across it).
    #[serde(default = "one_thread")]
    pub threads: usize,
    /// Set-up (`init`) wall time (ms).
    pub setup_ms: f64,
    /// Max particle distance to the reference at [`ERROR_TIME`] (m); `None` if diverged first.
    pub error: Option<f64>,
    /// Largest spring strain `| |d| - L | / L` over the frames of the run.
    pub max_strain: f64,
    /// Mean kinetic energy over the frames of the run's second half, over the reference's.
    pub kinetic_energy_ratio: Option<f64>,
    /// True when the run met the divergence rule of `timestep run`.
    pub diverged: bool,
    /// True when the candidate stopped after its [`PROBE_FRAMES`]-frame probe, at over
    /// [`STOP_FACTOR`] times the largest budget: its times and strain are the probe's, its
    /// error and KE ratio unknown.
    #[serde(default)]
    pub stopped_early: bool,
}

/// The best a method does within one budget.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BudgetBest {
    /// Method name.
    pub method: String,
    /// Its best entry within the budget (lowest error), if any fits.
    pub entry: Option<BudgetEntry>,
}

/// One budget's verdict.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BudgetVerdict {
    /// CPU budget per frame (ms).
    pub budget_ms: f64,
    /// Per method, in candidate order.
    pub best: Vec<BudgetBest>,
    /// Label of the lowest-error entry within the budget.
    pub winner: Option<String>,
}

/// The table for one scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameBudget {
    /// Scene name.
    pub scene: String,
    /// Frame length (s).
    pub frame: f64,
    /// The reference's own measures (its `error` is 0 and its ratio 1).
    pub reference: BudgetEntry,
    /// Every candidate, in order.
    pub entries: Vec<BudgetEntry>,
    /// Each budget's verdict.
    pub budgets: Vec<BudgetVerdict>,
}

fn configured(name: &str, settings: MethodSettings) -> Box<dyn Integrator> {
    by_name_configured(name, &settings).expect("a registry method with valid settings")
}

/// XPBD substeps per frame of the standard candidates, in both constraint orders.
pub const XPBD_SUBSTEPS: [usize; 8] = [1, 2, 5, 10, 20, 40, 80, 160];

/// From this many particles on (cloth-64), XPBD also runs at 240 substeps a frame.
pub const XPBD_240_FROM_PARTICLES: usize = 4096;

/// Tether slacks of the standard candidates (XPBD with long-range attachments).
pub const TETHER_SLACKS: [f64; 2] = [1.0, 1.05];

/// Substeps per frame of the tethered XPBD candidates.
pub const TETHER_SUBSTEPS: [usize; 6] = [2, 4, 6, 8, 10, 20];

/// The standard candidates for a scene of `particles` particles, `pinned` of them pinned:
/// symplectic Euler at 20-320 steps per frame; XPBD at 1-160 substeps (and 240 from
/// [`XPBD_240_FROM_PARTICLES`] particles on) in each constraint order, at 5-20 with 2 or 4
/// passes, and with tethers of slack 1 and 1.05 at 2-20 substeps when a particle is pinned;
/// backward Euler and linearized backward Euler at one step; projective dynamics at one step
/// with 5-50 iterations under every acceleration.
pub fn candidates_for(particles: usize, pinned: usize) -> Vec<BudgetCandidate> {
    let mut list = Vec::new();
    let mut push = |label: String, method: Box<dyn Integrator>, steps_per_frame| {
        list.push(BudgetCandidate {
            label,
            method,
            steps_per_frame,
        })
    };
    for n in [20, 40, 80, 160, 320] {
        let m = configured("symplectic-euler", MethodSettings::default());
        push(format!("symplectic-euler x{n}"), m, n);
    }
    let big = particles >= XPBD_240_FROM_PARTICLES;
    let substeps = XPBD_SUBSTEPS.into_iter().chain(big.then_some(240));
    for n in substeps {
        for order in ConstraintOrder::ALL {
            let settings = MethodSettings {
                order: Some(order),
                ..MethodSettings::default()
            };
            let m = configured("xpbd", settings);
            push(format!("xpbd x{n} {}", order.as_str()), m, n);
        }
    }
    // More Gauss-Seidel passes per substep: less stretch left for the same substeps.
    for (n, iterations) in [(5, 4), (10, 2), (10, 4), (20, 2)] {
        let settings = MethodSettings {
            iterations: Some(iterations),
            ..MethodSettings::default()
        };
        let m = configured("xpbd", settings);
        push(format!("xpbd x{n} {iterations} it"), m, n);
    }
    // Long-range attachments (Kim, Chentanez, Muller 2012): only where a particle is pinned.
    for slack in TETHER_SLACKS.into_iter().filter(|_| pinned > 0) {
        for n in TETHER_SUBSTEPS {
            let settings = MethodSettings {
                tethers: Some(slack),
                ..MethodSettings::default()
            };
            let m = configured("xpbd", settings);
            push(format!("xpbd x{n} tethers {slack}"), m, n);
        }
    }
    for name in ["backward-euler", "linearized-backward-euler"] {
        push(
            name.to_string(),
            configured(name, MethodSettings::default()),
            1,
        );
    }
    for accelerate in Acceleration::ALL {
        for iterations in [5, 10, 20, 50] {
            let settings = MethodSettings {
                iterations: Some(iterations),
                accelerate: Some(accelerate),
                ..MethodSettings::default()
            };
            let label = format!(
                "projective-dynamics {} {iterations} it",
                accelerate.as_str()
            );
            push(label, configured("projective-dynamics", settings), 1);
        }
    }
    list
}

/// Labels of the report's candidates: one or a few of each kind of [`standard_candidates`],
/// so the report's table stays within its time (the full table: `timestep advise --scene
/// cloth-32 --budget-ms 1,4,16`).
pub const REPORT_CANDIDATES: [&str; 21] = [
    "symplectic-euler x20",
    "symplectic-euler x40",
    "symplectic-euler x80",
    "symplectic-euler x160",
    "symplectic-euler x320",
    "xpbd x1 scene",
    "xpbd x5 scene",
    "xpbd x10 scene",
    "xpbd x20 scene",
    "xpbd x40 scene",
    "xpbd x10 coloured",
    "xpbd x20 coloured",
    "xpbd x40 coloured",
    "xpbd x4 tethers 1",
    "xpbd x10 tethers 1",
    "xpbd x20 tethers 1",
    "backward-euler",
    "linearized-backward-euler",
    "projective-dynamics none 5 it",
    "projective-dynamics lbfgs 10 it",
    "projective-dynamics lbfgs 20 it",
];

/// The report's frame-budget candidates: [`REPORT_CANDIDATES`] of [`standard_candidates`], in
/// that list's order.
pub fn report_candidates() -> Vec<BudgetCandidate> {
    let mut all = standard_candidates();
    REPORT_CANDIDATES
        .iter()
        .filter_map(|label| {
            let at = all.iter().position(|c| c.label == *label)?;
            Some(all.swap_remove(at))
        })
        .collect()
}

/// The standard candidates of [`candidates_for`] on `scene`.
pub fn scene_candidates(scene: &Scene) -> Vec<BudgetCandidate> {
    let particles = scene.system.particles();
    candidates_for(particles.len(), particles.pinned().len())
}

/// The standard candidates of [`candidates_for`] for a scene under
/// [`XPBD_240_FROM_PARTICLES`] particles with a pinned particle (cloth-16, cloth-32).
pub fn standard_candidates() -> Vec<BudgetCandidate> {
    candidates_for(1, 1)
}

fn one_thread() -> usize {
    1
}

/// CPU time of the process (s), every thread's: `CLOCK_PROCESS_CPUTIME_ID` on Unix, else wall
/// time. The table's runs are the process's only work while they are timed.
fn cpu_seconds(wall: &std::time::Instant) -> f64 {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `ts` is a valid timespec to write; the clock id is a constant.
        if unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) } == 0 {
            return ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9;
        }
    }
    wall.elapsed().as_secs_f64()
}

/// Threads of the rayon pool this runs in (1 without the `parallel` feature).
fn pool_threads() -> usize {
    #[cfg(feature = "parallel")]
    {
        rayon::current_num_threads()
    }
    #[cfg(not(feature = "parallel"))]
    {
        1
    }
}

/// Largest `| |d| - L | / L` over the springs with a rest length.
fn max_strain(springs: &[Spring], x: &[f64]) -> f64 {
    springs
        .iter()
        .filter(|s| s.rest_length > 0.0)
        .map(|s| {
            let d: f64 = (0..3)
                .map(|c| (x[3 * s.i + c] - x[3 * s.j + c]).powi(2))
                .sum::<f64>()
                .sqrt();
            (d - s.rest_length).abs() / s.rest_length
        })
        .fold(0.0, f64::max)
}

/// What one run saw at its frames.
struct FrameMeasures {
    positions_at_error_time: Option<Vec<f64>>,
    max_strain: f64,
    kinetic_sum: f64,
    kinetic_frames: usize,
    stepping_seconds: f64,
    stepping_wall_seconds: f64,
    frames: usize,
}

/// Run `method` at `steps_per_frame` to [`RUN_TIME`], measuring at every frame.
fn measure(
    scene: &Scene,
    method: &dyn Integrator,
    steps_per_frame: usize,
    run_time: f64,
) -> Result<(FrameMeasures, f64, bool), PrecisionError> {
    let frame = 1.0 / FRAME_RATE;
    let dt = frame / steps_per_frame as f64;
    let fail = |source: RunFailure| PrecisionError::Run {
        method: method.info().name.to_string(),
        dt,
        source,
    };
    let error_step = (ERROR_TIME * FRAME_RATE).round() as usize * steps_per_frame;
    let half_frames = (RUN_TIME * FRAME_RATE / 2.0).round() as usize;
    let mut seen = FrameMeasures {
        positions_at_error_time: None,
        max_strain: 0.0,
        kinetic_sum: 0.0,
        kinetic_frames: 0,
        stepping_seconds: 0.0,
        stepping_wall_seconds: 0.0,
        frames: 0,
    };
    let wall = std::time::Instant::now();
    let (mut last, mut last_wall) = (0.0, 0.0);
    let run = run_scene(
        scene,
        method,
        Schedule::Fixed { dt },
        run_time,
        DEFAULT_MAX_STEPS,
        &mut |observation, s, _| {
            let Observation::Step(k) = observation else {
                return;
            };
            if k == 0 {
                last = cpu_seconds(&wall);
                last_wall = wall.elapsed().as_secs_f64();
                return;
            }
            if k % steps_per_frame != 0 {
                return;
            }
            seen.stepping_seconds += cpu_seconds(&wall) - last;
            seen.stepping_wall_seconds += wall.elapsed().as_secs_f64() - last_wall;
            seen.frames += 1;
            seen.max_strain = seen.max_strain.max(max_strain(&scene.springs, &s.x));
            if k == error_step {
                seen.positions_at_error_time = Some(s.x.clone());
            }
            if seen.frames > half_frames {
                seen.kinetic_sum += scene.system.kinetic_energy(s);
                seen.kinetic_frames += 1;
            }
            last = cpu_seconds(&wall);
            last_wall = wall.elapsed().as_secs_f64();
        },
    )
    .map_err(fail)?;
    Ok((seen, run.setup_seconds, run.summary.diverged()))
}

fn entry(
    label: String,
    method: &dyn Integrator,
    steps_per_frame: usize,
    seen: &FrameMeasures,
    setup: f64,
    diverged: bool,
    reference: Option<(&[f64], f64)>,
) -> BudgetEntry {
    let kinetic = seen.kinetic_sum / seen.kinetic_frames.max(1) as f64;
    let (error, ratio) = match reference {
        Some((x_ref, k_ref)) => (
            seen.positions_at_error_time
                .as_ref()
                .map(|x| crate::max_particle_distance(x, x_ref)),
            (seen.kinetic_frames > 0 && !diverged).then(|| kinetic / k_ref),
        ),
        None => (Some(0.0), Some(1.0)),
    };
    BudgetEntry {
        label,
        method: method.info().name.to_string(),
        steps_per_frame,
        iterations: method.iterations(),
        accelerate: method.acceleration().map(|a| a.as_str().to_string()),
        tethers: method.tethers(),
        order: method.constraint_order().map(|o| o.as_str().to_string()),
        ms_per_frame: 1e3 * seen.stepping_seconds / seen.frames.max(1) as f64,
        wall_ms_per_frame: 1e3 * seen.stepping_wall_seconds / seen.frames.max(1) as f64,
        threads: pool_threads(),
        setup_ms: 1e3 * setup,
        error: error.filter(|_| !diverged || seen.positions_at_error_time.is_some()),
        max_strain: seen.max_strain,
        kinetic_energy_ratio: ratio,
        diverged,
        stopped_early: false,
    }
}

/// Measure `candidates` on `scene` against RK4 at 1/30720 s and give each of `budgets_ms`
/// its verdict; `progress` is called after each run with its entry.
pub fn frame_budget(
    scene: &Scene,
    candidates: &[BudgetCandidate],
    budgets_ms: &[f64],
    progress: &mut dyn FnMut(&BudgetEntry),
) -> Result<FrameBudget, PrecisionError> {
    let pool = crate::step_pool::StepPool::new();
    let rk4 = configured(crate::REFERENCE_METHOD, MethodSettings::default());
    let (reference_seen, reference) = pool.install(|| {
        let (seen, setup, diverged) =
            measure(scene, rk4.as_ref(), REFERENCE_STEPS_PER_FRAME, RUN_TIME)?;
        let label = format!("reference: rk4 x{REFERENCE_STEPS_PER_FRAME}");
        let e = entry(
            label,
            rk4.as_ref(),
            REFERENCE_STEPS_PER_FRAME,
            &seen,
            setup,
            diverged,
            None,
        );
        Ok::<_, PrecisionError>((seen, e))
    })?;
    let diverged = reference.diverged;
    let x_ref = reference_seen
        .positions_at_error_time
        .clone()
        .filter(|_| !diverged)
        .ok_or_else(|| PrecisionError::ReferenceNotConverged {
            scene: scene.name.clone(),
            halvings: 0,
            dt: 1.0 / (FRAME_RATE * REFERENCE_STEPS_PER_FRAME as f64),
            check_difference: f64::INFINITY,
            allowed: 0.0,
        })?;
    let k_ref = reference_seen.kinetic_sum / reference_seen.kinetic_frames.max(1) as f64;
    let stop_ms = STOP_FACTOR * budgets_ms.iter().copied().fold(0.0, f64::max);
    let probe_time = PROBE_FRAMES as f64 / FRAME_RATE;
    let mut entries = Vec::new();
    for c in candidates {
        let e = pool.install(|| candidate_entry(scene, c, probe_time, stop_ms, (&x_ref, k_ref)))?;
        progress(&e);
        entries.push(e);
    }
    let budgets = budgets_ms.iter().map(|&b| verdict(&entries, b)).collect();
    Ok(FrameBudget {
        scene: scene.name.clone(),
        frame: 1.0 / FRAME_RATE,
        reference,
        entries,
        budgets,
    })
}

/// Candidate `c`'s entry: a probe of `probe_time`, stopped there when a frame costs more than
/// `stop_ms`, else the full run scored against `reference` (positions at the error time and
/// the mean kinetic energy of the second second).
fn candidate_entry(
    scene: &Scene,
    c: &BudgetCandidate,
    probe_time: f64,
    stop_ms: f64,
    (x_ref, k_ref): (&[f64], f64),
) -> Result<BudgetEntry, PrecisionError> {
    let (method, spf) = (c.method.as_ref(), c.steps_per_frame);
    let (probe, setup, diverged) = measure(scene, method, spf, probe_time)?;
    let probe_ms = 1e3 * probe.stepping_seconds / probe.frames.max(1) as f64;
    Ok(if probe_ms > stop_ms && !diverged {
        let e = entry(c.label.clone(), method, spf, &probe, setup, false, None);
        BudgetEntry {
            error: None,
            kinetic_energy_ratio: None,
            stopped_early: true,
            ..e
        }
    } else {
        let (seen, setup, diverged) = measure(scene, method, spf, RUN_TIME)?;
        let reference = Some((x_ref, k_ref));
        entry(
            c.label.clone(),
            method,
            spf,
            &seen,
            setup,
            diverged,
            reference,
        )
    })
}

/// The best entry of each method within `budget_ms`, and the winner (lowest error).
fn verdict(entries: &[BudgetEntry], budget_ms: f64) -> BudgetVerdict {
    let fits = |e: &&BudgetEntry| !e.diverged && e.error.is_some() && e.ms_per_frame <= budget_ms;
    let lowest = |a: &&BudgetEntry, b: &&BudgetEntry| a.error.unwrap().total_cmp(&b.error.unwrap());
    let mut methods: Vec<&str> = Vec::new();
    for e in entries {
        if !methods.contains(&e.method.as_str()) {
            methods.push(&e.method);
        }
    }
    let best = methods
        .iter()
        .map(|&m| BudgetBest {
            method: m.to_string(),
            entry: entries
                .iter()
                .filter(|e| e.method == m)
                .filter(fits)
                .min_by(lowest)
                .cloned(),
        })
        .collect();
    let winner = entries
        .iter()
        .filter(fits)
        .min_by(lowest)
        .map(|e| e.label.clone());
    BudgetVerdict {
        budget_ms,
        best,
        winner,
    }
}

/// The table as Markdown, every number [`readable`] (a diverged entry's strain is `1e150`,
/// not 150 digits): one row per budget (the best of each method: error at 0.5 s, max
/// strain, kinetic-energy ratio), then every entry.
pub fn frame_budget_markdown(table: &FrameBudget) -> String {
    let cell = |e: &BudgetEntry| {
        format!(
            "{}: {} m, strain {}, KE {}",
            e.label,
            readable(e.error.unwrap_or(f64::NAN)),
            readable(e.max_strain),
            readable(e.kinetic_energy_ratio.unwrap_or(f64::NAN))
        )
    };
    let mut out = format!(
        "### {} at {} frames per second\n\nReference: {}, strain {}.\n\n| budget (ms/frame) | winner |",
        table.scene,
        FRAME_RATE,
        table.reference.label,
        readable(table.reference.max_strain)
    );
    let methods: Vec<&str> = table.budgets.first().map_or(Vec::new(), |b| {
        b.best.iter().map(|m| m.method.as_str()).collect()
    });
    for m in &methods {
        out.push_str(&format!(" {m} |"));
    }
    out.push_str(&format!("\n|---|---|{}\n", "---|".repeat(methods.len())));
    for b in &table.budgets {
        out.push_str(&format!(
            "| {} | {} |",
            readable(b.budget_ms),
            b.winner.as_deref().unwrap_or("none fits")
        ));
        for m in &b.best {
            match &m.entry {
                Some(e) => out.push_str(&format!(" {} |", cell(e))),
                None => out.push_str(" - |"),
            }
        }
        out.push('\n');
    }
    out.push_str("\n| candidate | ms/frame | wall ms/frame | threads | set-up ms | error at 0.5 s (m) | max strain | KE ratio (1-2 s) | diverged |\n|---|---|---|---|---|---|---|---|---|\n");
    for e in std::iter::once(&table.reference).chain(&table.entries) {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            e.label,
            readable(e.ms_per_frame),
            readable(e.wall_ms_per_frame),
            e.threads,
            readable(e.setup_ms),
            e.error.map_or("-".to_string(), readable),
            readable(e.max_strain),
            e.kinetic_energy_ratio.map_or("-".to_string(), readable),
            if e.stopped_early {
                "stopped after its probe"
            } else if e.diverged {
                "yes"
            } else {
                "no"
            }
        ));
    }
    out
}
