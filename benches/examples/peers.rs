//! timestep beside the Rust ODE libraries a user would pick instead, side by side in one run.
//!
//! `cargo run --release -p timestep-benches --example peers -- [--json] [--out DIR] [--pairs]
//! [--no-bdf] [--methods M,M,...] [--budget SECONDS] [--reference-budget SECONDS]
//! [--reference-halvings N] SCENE...`
//!
//! Per scene over 1 s: timestep's work-precision sweep (`timestep-precision`, every method, or
//! the `--methods` subset, from 0.9 x its measured stable dt, halving; `--budget` ends a method's
//! sweep, `--reference-*` set how far the rk4 reference halves) and the peers, ode_solvers 0.6.2
//! (Dopri5 at rtol = atol 1e-3, 1e-6 and 1e-8 with its stiffness test off; Rk4 at rk4's stable dt)
//! and diffsol 0.19 (tsit45 at 1e-3, 1e-6 and 1e-8; BDF with a sparse faer matrix and LU at 1e-3
//! and 1e-6, Jacobian from exact Jacobian-vector products). Every peer's right-hand side is
//! timestep's own force evaluation (`System::accelerations_at` through `ParticleOde`), so the
//! table compares integrators, not force code; every error is against the same reference as
//! `timestep work-precision`. Writes `peers.json` (`{rows, headline}`), `peers.md` and the sweep's
//! work-precision outputs (`work-precision-SCENE/`: charts, `points.json`, `cheapest.md`) to
//! `--out` (default `target/peers`); `--json` prints the JSON. Timed runs go one at a time
//! (median of 3, or 1 when a run exceeds 1 s).
//! timestep's embedded pairs dopri5 and tsit5 run at rtol = atol 1e-3 and 1e-6 through the
//! same timing as the peers (and, named in `--methods`, join the sweep as tolerance sweeps);
//! `--pairs` runs only them and diffsol's tsit45 (no sweep, no other peer) and writes
//! `pairs.json` and `pairs.md` with the time ratio to tsit45 per tolerance.
use diffsol::{FaerSparseLU, FaerSparseMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason};
use serde::Serialize;
use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::Instant;
use timestep_integrators::{
    embedded_pair, registry, simulate_adaptive, AdaptiveOptions, OdeSystem, ParticleOde, Tolerances,
};
use timestep_model::{JacobianSink, Matrix3, System, Wrt};
use timestep_precision::{
    position_error, sweep, Reference, ReferenceOptions, SweepOptions, WorkPrecision,
};
use timestep_scenes::Scene;

/// Simulated time of every run (s).
const T_END: f64 = 1.0;
/// Errors of the headline (m).
const HEADLINE_ERRORS: [f64; 2] = [2e-2, 2e-3];
/// Tolerances (rtol = atol) of the adaptive explicit peers: the 1e-3 and 1e-6, and
/// 1e-8 so that some peer reaches the 2e-3 m headline level on cloth-32.
const ADAPTIVE_TOLERANCES: [f64; 3] = [1e-3, 1e-6, 1e-8];
/// Scene of the headline when given.
const HEADLINE_SCENE: &str = "cloth-32";
/// Timed repeats of a peer configuration (median kept); one when a run exceeds `SLOW_RUN`.
const REPEATS: usize = 3;
/// A run longer than this (s) is timed once.
const SLOW_RUN: f64 = 1.0;
/// Tolerances (rtol = atol) of timestep's embedded pairs and the peers' adaptive methods.
const PAIR_TOLERANCES: [f64; 2] = [1e-3, 1e-6];

/// One configuration's run, timestep or peer.
#[derive(Debug, Clone, Serialize)]
struct Row {
    scene: String,
    library: &'static str,
    method: String,
    /// Settings in words: `dt = ...` or `rtol = atol = ...`.
    settings: String,
    steps: Option<u64>,
    rhs_evals: Option<u64>,
    jacobian_evals: Option<u64>,
    factorizations: Option<u64>,
    /// Wall time (s) of a whole run: set-up and stepping (median of the timed runs).
    seconds: f64,
    /// Of which set-up (s): building the problem (diffsol's sparsity probe) or the stepper.
    setup_seconds: Option<f64>,
    /// Max over particles of the position error at t_end against the reference (m).
    error: Option<f64>,
    /// Below the reference's resolution: the error is an upper bound of the check, not resolved.
    resolved: bool,
    /// Why the run has no error (it stopped or diverged).
    failure: Option<String>,
}

/// One headline comparison at a target error.
#[derive(Debug, Clone, Serialize)]
struct Headline {
    scene: String,
    error: f64,
    timestep_method: Option<String>,
    timestep_dt: Option<f64>,
    timestep_seconds: Option<f64>,
    /// The timestep row's settings (`dt = ...` or `rtol = atol = ...`).
    timestep_settings: Option<String>,
    peer: Option<String>,
    peer_settings: Option<String>,
    peer_seconds: Option<f64>,
    /// `peer_seconds / timestep_seconds`: how many times faster timestep is.
    ratio: Option<f64>,
}

#[derive(Serialize)]
struct Output {
    rows: Vec<Row>,
    headline: Vec<Headline>,
}

fn main() {
    if let Err(e) = run() {
        eprintln!("peers: {e}");
        std::process::exit(2);
    }
}

fn run() -> Result<(), String> {
    let mut json = false;
    let mut pairs_only = false;
    // `--no-bdf`: leave out diffsol's BDF rows (minutes per row on cloth-32, never the fastest).
    let mut with_bdf = true;
    let mut out = default_out();
    let mut scenes = Vec::new();
    let mut methods: Option<Vec<String>> = None;
    let mut options = SweepOptions {
        t_end: Some(T_END),
        ..SweepOptions::default()
    };
    let mut args = std::env::args().skip(1);
    let seconds = |flag: &str, v: Option<String>| -> Result<f64, String> {
        let v = v.ok_or(format!("{flag} needs a number of seconds"))?;
        match v.parse::<f64>() {
            Ok(s) if s > 0.0 && s.is_finite() => Ok(s),
            _ => Err(format!("{flag} {v}: expected a positive number of seconds")),
        }
    };
    while let Some(a) = args.next() {
        match a.as_str() {
            "--json" => json = true,
            "--pairs" => pairs_only = true,
            "--no-bdf" => with_bdf = false,
            "--out" => out = PathBuf::from(args.next().ok_or("--out needs a directory")?),
            "--methods" => {
                let list = args
                    .next()
                    .ok_or("--methods needs a comma-separated list")?;
                methods = Some(list.split(',').map(str::to_string).collect());
            }
            "--budget" => options.budget = seconds("--budget", args.next())?,
            "--reference-budget" => {
                options.reference.budget = seconds("--reference-budget", args.next())?
            }
            "--reference-halvings" => {
                let v = args.next().ok_or("--reference-halvings needs a count")?;
                options.reference.max_halvings = v
                    .parse()
                    .map_err(|_| format!("--reference-halvings {v}: expected a count"))?;
            }
            flag if flag.starts_with("--") => {
                return Err(format!(
                    "unknown flag {flag} (valid: --json, --out DIR, --pairs, --no-bdf, --methods M,M,..., \
                     --budget SECONDS, --reference-budget SECONDS, --reference-halvings N)"
                ))
            }
            _ => scenes.push(a),
        }
    }
    // The timestep methods of the sweep: all, or the `--methods` subset (checked by name).
    // The fixed-dt methods of the sweep, and the embedded pairs it sweeps over tolerances
    // (as `timestep work-precision` splits `--method`).
    let pair_names = timestep_integrators::pair_names();
    let integrators: Vec<Box<dyn timestep_integrators::Integrator>> = match &methods {
        None => registry(),
        Some(names) => names
            .iter()
            .filter(|n| !pair_names.contains(&n.as_str()))
            .map(|n| timestep_integrators::by_name(n).map_err(|e| format!("--methods: {e}")))
            .collect::<Result<_, _>>()?,
    };
    if let Some(names) = &methods {
        options.pairs = names
            .iter()
            .filter(|n| pair_names.contains(&n.as_str()))
            .cloned()
            .collect();
    }
    if scenes.is_empty() {
        return Err("give at least one scene, e.g. cloth-16 cloth-32".into());
    }
    let loaded: Vec<Scene> = scenes
        .iter()
        .map(|s| timestep_scenes::load(s).map_err(|e| format!("scene {s}: {e}")))
        .collect::<Result<_, _>>()?;
    std::fs::create_dir_all(out.join("reference"))
        .map_err(|e| format!("--out {}: {e}", out.display()))?;
    options.cache_dir = Some(out.join("reference"));
    if pairs_only {
        return pairs_run(&loaded, &out, json);
    }
    let mut rows = Vec::new();
    let mut sweeps = Vec::new();
    for sc in &loaded {
        eprintln!(
            "{}: timestep sweep (every method, stable dt measured first)",
            sc.name
        );
        let wp = sweep(sc, &integrators, &options).map_err(|e| format!("{}: {e}", sc.name))?;
        eprintln!("{}: reference {}", sc.name, wp.reference.description);
        // The sweep's own outputs, as `timestep work-precision --out` writes them.
        let wp_dir = out.join(format!("work-precision-{}", sc.name));
        std::fs::create_dir_all(&wp_dir).map_err(|e| format!("{}: {e}", wp_dir.display()))?;
        timestep_precision::write_outputs(&wp, &wp_dir).map_err(|e| e.to_string())?;
        rows.extend(timestep_rows(sc, &wp));
        rows.extend(pair_rows(sc, &wp.reference));
        let rk4_dt = wp
            .starts
            .iter()
            .find(|s| s.method == "rk4")
            .map(|s| s.start_dt)
            .ok_or("the sweep has no rk4 start")?;
        rows.extend(peer_rows(sc, &wp.reference, rk4_dt, with_bdf));
        sweeps.push(wp);
        // Each scene's rows as soon as they are measured, so a later scene's failure keeps them.
        let scene_rows: Vec<&Row> = rows.iter().filter(|r| r.scene == sc.name).collect();
        let partial = serde_json::to_string_pretty(&scene_rows).map_err(|e| e.to_string())?;
        write(
            &out.join(format!("peers-{}.json", sc.name)),
            &(partial + "\n"),
        )?;
    }
    let headline_scene = loaded
        .iter()
        .map(|s| s.name.as_str())
        .find(|&n| n == HEADLINE_SCENE)
        .unwrap_or(loaded.last().expect("at least one scene").name.as_str())
        .to_string();
    let headline = HEADLINE_ERRORS
        .iter()
        .map(|&e| headline_at(&rows, &headline_scene, e))
        .collect();
    let output = Output { rows, headline };
    let text = serde_json::to_string_pretty(&output).map_err(|e| e.to_string())? + "\n";
    let md = markdown(&output, &sweeps);
    emit(&out, "peers", &text, &md, json)
}

/// Write `{stem}.json` and `{stem}.md` to `out`, and print the JSON (`--json`) or the Markdown.
fn emit(out: &Path, stem: &str, text: &str, md: &str, json: bool) -> Result<(), String> {
    let json_path = out.join(format!("{stem}.json"));
    write(&json_path, text)?;
    write(&out.join(format!("{stem}.md")), md)?;
    if json {
        print!("{text}");
    } else {
        print!("{md}");
        eprintln!("wrote {} and {stem}.md", json_path.display());
    }
    Ok(())
}

fn default_out() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target"))
        .join("peers")
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("writing {}: {e}", path.display()))
}

/// The sweep's points as rows, with each point's work counted by one more untimed run.
fn timestep_rows(sc: &Scene, wp: &WorkPrecision) -> Vec<Row> {
    wp.points
        .iter()
        .map(|p| {
            // A pair's point is a tolerance, its dt the mean step; count its work by a run of
            // the pair at that tolerance, not by a fixed-step run.
            let (settings, stats) = match p.rtol {
                Some(tol) => (
                    format!(
                        "rtol = atol = {tol:e} (sweep point, mean dt = {:.4e})",
                        p.dt
                    ),
                    timestep_pair(sc, &p.method, tol)
                        .ok()
                        .map(|r| (r.rhs_evals, 0, 0)),
                ),
                None => (
                    format!("dt = {:.4e}", p.dt),
                    work_of(sc, &p.method, p.dt)
                        .map(|s| (s.force_evals, s.jacobian_evals, s.factorizations)),
                ),
            };
            Row {
                scene: sc.name.clone(),
                library: "timestep",
                method: p.method.clone(),
                settings,
                steps: Some(p.steps as u64),
                rhs_evals: stats.map(|s| s.0),
                jacobian_evals: stats.map(|s| s.1),
                factorizations: stats.map(|s| s.2),
                seconds: p.seconds,
                setup_seconds: None,
                error: p.error,
                resolved: p.resolved,
                failure: p.diverged.then(|| "diverged".to_string()),
            }
        })
        .collect()
}

/// timestep's embedded pairs dopri5 and tsit5 at each of [`PAIR_TOLERANCES`], timed as a peer.
fn pair_rows(sc: &Scene, reference: &Reference) -> Vec<Row> {
    let mut peers: Vec<Peer> = Vec::new();
    for tol in PAIR_TOLERANCES {
        for method in ["dopri5", "tsit5"] {
            peers.push(Peer {
                library: "timestep",
                method,
                settings: format!("rtol = atol = {tol:e}"),
                run: Box::new(move || timestep_pair(sc, method, tol)),
            });
        }
    }
    peers
        .iter()
        .map(|p| {
            eprintln!("{}: {} {} ({})", sc.name, p.library, p.method, p.settings);
            timed_peer(sc, reference, p)
        })
        .collect()
}

/// One error-controlled run of a timestep pair from the initial state, as a peer run.
fn timestep_pair(sc: &Scene, method: &str, tol: f64) -> Result<PeerRun, String> {
    let t0 = Instant::now();
    let rk = embedded_pair(method).ok_or("not a pair")?;
    let tolerances = Tolerances::new(tol, tol).map_err(|e| e.to_string())?;
    let energy_scale = sc.system.is_passive().then(|| sc.energy_scale());
    let options = AdaptiveOptions::new(tolerances, T_END, energy_scale);
    let mut state = sc.initial.clone();
    let setup_seconds = t0.elapsed().as_secs_f64();
    let s = simulate_adaptive(&sc.system, &rk, &mut state, &options, &mut |_, _| {})
        .map_err(|e| e.to_string())?;
    if let Some(f) = s.failure {
        return Err(f.to_string());
    }
    Ok(PeerRun {
        x: state.x,
        steps: s.accepted_steps as u64,
        rhs_evals: s.force_evals,
        jacobian_evals: None,
        factorizations: None,
        setup_seconds,
    })
}

/// `--pairs`: timestep's dopri5 and tsit5 beside diffsol's tsit45 at the same tolerances, one
/// run at a time in one process, with the time ratio to tsit45.
fn pairs_run(scenes: &[Scene], out: &Path, json: bool) -> Result<(), String> {
    let mut rows = Vec::new();
    let mut md = String::from("## timestep's embedded pairs beside diffsol's tsit45\n\n");
    for sc in scenes {
        let reference = Reference::obtain(
            sc,
            T_END,
            Some(&out.join("reference")),
            &ReferenceOptions::default(),
        )
        .map_err(|e| format!("{}: {e}", sc.name))?;
        eprintln!("{}: reference {}", sc.name, reference.description);
        let mut scene_rows = pair_rows(sc, &reference);
        for tol in PAIR_TOLERANCES {
            eprintln!("{}: diffsol 0.19 tsit45 (rtol = atol = {tol:e})", sc.name);
            let p = Peer {
                library: "diffsol 0.19",
                method: "tsit45",
                settings: format!("rtol = atol = {tol:e}"),
                run: Box::new(move || diffsol_run(sc, tol, DiffsolMethod::Tsit45)),
            };
            scene_rows.push(timed_peer(sc, &reference, &p));
        }
        md.push_str(&format!(
            "### {} over {T_END} s\n\nReference: {}\n\n| tolerance | method | steps | RHS evals | seconds | error (m) | time / tsit45 | error / tsit45 |\n|---|---|---|---|---|---|---|---|\n",
            sc.name, reference.description
        ));
        for tol in PAIR_TOLERANCES {
            let settings = format!("rtol = atol = {tol:e}");
            let at: Vec<&Row> = scene_rows
                .iter()
                .filter(|r| r.settings == settings)
                .collect();
            let peer = at.iter().find(|r| r.method == "tsit45").copied();
            for r in &at {
                let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
                    (Some(a), Some(b)) if b > 0.0 => format!("{:.3}", a / b),
                    _ => "-".into(),
                };
                md.push_str(&format!(
                    "| {tol:e} | {} {} | {} | {} | {:.4} | {} | {} | {} |\n",
                    r.library,
                    r.method,
                    opt(r.steps),
                    opt(r.rhs_evals),
                    r.seconds,
                    r.failure
                        .clone()
                        .or(r.error.map(|e| format!("{e:.3e}")))
                        .unwrap_or("-".into()),
                    ratio(Some(r.seconds), peer.map(|p| p.seconds)),
                    ratio(r.error, peer.and_then(|p| p.error)),
                ));
            }
        }
        md.push('\n');
        rows.extend(scene_rows);
    }
    let text = serde_json::to_string_pretty(&rows).map_err(|e| e.to_string())? + "\n";
    emit(out, "pairs", &text, &md, json)
}

/// The evaluation counts of a run of `method` at `dt` (untimed).
fn work_of(sc: &Scene, method: &str, dt: f64) -> Option<timestep_integrators::EvalStats> {
    let integrator = timestep_integrators::by_name(method).ok()?;
    let mut stepper = integrator.init(&sc.system).ok()?;
    let mut state = sc.initial.clone();
    let options = timestep_precision::run_options(sc, dt, T_END);
    timestep_integrators::simulate(
        &sc.system,
        stepper.as_mut(),
        &mut state,
        &options,
        &mut |_, _| {},
    )
    .ok()?;
    Some(stepper.stats())
}

/// What one peer run produced.
struct PeerRun {
    /// Final positions (flat 3n).
    x: Vec<f64>,
    steps: u64,
    rhs_evals: u64,
    jacobian_evals: Option<u64>,
    factorizations: Option<u64>,
    setup_seconds: f64,
}

/// A peer configuration: library, method, settings, and a run from the scene's initial state.
struct Peer<'a> {
    library: &'static str,
    method: &'static str,
    settings: String,
    run: Box<dyn Fn() -> Result<PeerRun, String> + 'a>,
}

fn peer_rows(sc: &Scene, reference: &Reference, rk4_dt: f64, with_bdf: bool) -> Vec<Row> {
    let mut peers: Vec<Peer> = Vec::new();
    for tol in ADAPTIVE_TOLERANCES {
        peers.push(Peer {
            library: "ode_solvers 0.6.2",
            method: "Dopri5",
            settings: format!("rtol = atol = {tol:e}, stiffness test off"),
            run: Box::new(move || ode_solvers_dopri5(sc, tol)),
        });
    }
    peers.push(Peer {
        library: "ode_solvers 0.6.2",
        method: "Rk4",
        settings: format!(
            "dt = {:.4e} (0.9 x rk4's measured stable dt, rounded to divide 1 s)",
            T_END / (T_END / rk4_dt).ceil()
        ),
        run: Box::new(move || ode_solvers_rk4(sc, rk4_dt)),
    });
    for tol in ADAPTIVE_TOLERANCES {
        peers.push(Peer {
            library: "diffsol 0.19",
            method: "tsit45",
            settings: format!("rtol = atol = {tol:e}"),
            run: Box::new(move || diffsol_run(sc, tol, DiffsolMethod::Tsit45)),
        });
    }
    for tol in [1e-3, 1e-6].into_iter().filter(|_| with_bdf) {
        peers.push(Peer {
            library: "diffsol 0.19",
            method: "bdf",
            settings: format!("rtol = atol = {tol:e}, FaerSparseMat + FaerSparseLU, exact J v"),
            run: Box::new(move || diffsol_run(sc, tol, DiffsolMethod::Bdf)),
        });
    }
    peers
        .iter()
        .map(|p| {
            eprintln!("{}: {} {} ({})", sc.name, p.library, p.method, p.settings);
            timed_peer(sc, reference, p)
        })
        .collect()
}

/// Run a peer configuration: once for the error and work, then timed (median of [`REPEATS`]).
fn timed_peer(sc: &Scene, reference: &Reference, p: &Peer) -> Row {
    let mut times = Vec::new();
    let t0 = Instant::now();
    let first = (p.run)();
    times.push(t0.elapsed().as_secs_f64());
    let row = |seconds: f64| Row {
        scene: sc.name.clone(),
        library: p.library,
        method: p.method.to_string(),
        settings: p.settings.clone(),
        steps: None,
        rhs_evals: None,
        jacobian_evals: None,
        factorizations: None,
        seconds,
        setup_seconds: None,
        error: None,
        resolved: true,
        failure: None,
    };
    match first {
        Err(failure) => Row {
            failure: Some(failure),
            ..row(times[0])
        },
        Ok(run) => {
            if times[0] <= SLOW_RUN {
                for _ in 0..REPEATS {
                    let t0 = Instant::now();
                    let again = (p.run)();
                    times.push(t0.elapsed().as_secs_f64());
                    std::hint::black_box(again.ok());
                }
                times.remove(0);
            }
            times.sort_by(f64::total_cmp);
            let error = position_error(reference, &run.x);
            Row {
                steps: Some(run.steps),
                rhs_evals: Some(run.rhs_evals),
                jacobian_evals: run.jacobian_evals,
                factorizations: run.factorizations,
                setup_seconds: Some(run.setup_seconds),
                error: error.is_finite().then_some(error),
                resolved: error >= reference.resolved_error,
                failure: (!error.is_finite()).then(|| "non-finite final state".to_string()),
                ..row(times[times.len() / 2])
            }
        }
    }
}

/// `y = (x, v)` stacked as timestep's `ParticleOde` does, at the scene's initial state.
fn initial_y(sc: &Scene) -> Vec<f64> {
    let mut y = sc.initial.x.clone();
    y.extend_from_slice(&sc.initial.v);
    y
}

/// ode_solvers' view of a scene: `y' = f(y)` by timestep's `ParticleOde`, counting calls.
struct OdeSolversRhs<'a> {
    ode: ParticleOde<'a>,
}

impl ode_solvers::System<f64, ode_solvers::DVector<f64>> for OdeSolversRhs<'_> {
    fn system(&self, t: f64, y: &ode_solvers::DVector<f64>, dy: &mut ode_solvers::DVector<f64>) {
        self.ode.rhs(t, y.as_slice(), dy.as_mut_slice());
    }
}

fn ode_solvers_dopri5(sc: &Scene, tol: f64) -> Result<PeerRun, String> {
    let t0 = Instant::now();
    let rhs = OdeSolversRhs {
        ode: ParticleOde { system: &sc.system },
    };
    let y0 = ode_solvers::DVector::from_vec(initial_y(sc));
    // peer-notes: the default stiffness test stops on cloth (`StiffnessDetected`), so it is
    // off (n_stiff = u32::MAX); Sparse output (every step stored) because Dense with an output
    // interval of t_end can return a wrong final state. Defaults otherwise: safety 0.9,
    // beta 0.04, step factor in [0.2, 10], h_max = t_end, h0 automatic.
    let mut solver = ode_solvers::Dopri5::from_param(
        rhs,
        0.0,
        T_END,
        T_END,
        y0,
        tol,
        tol,
        0.9,
        0.04,
        0.2,
        10.0,
        T_END,
        0.0,
        u32::MAX,
        u32::MAX,
        ode_solvers::OutputType::Sparse,
    );
    let setup = t0.elapsed().as_secs_f64();
    let stats = solver.integrate().map_err(|e| e.to_string())?;
    let (ts, ys) = solver.results().get();
    let (t_last, y_last) = (ts.last().copied(), ys.last());
    let y = y_last.ok_or("Dopri5 returned no state")?;
    if t_last != Some(T_END) {
        return Err(format!("Dopri5 ended at t = {t_last:?}, not {T_END}"));
    }
    Ok(PeerRun {
        x: y.as_slice()[..sc.system.dof()].to_vec(),
        steps: u64::from(stats.accepted_steps + stats.rejected_steps),
        rhs_evals: u64::from(stats.num_eval),
        jacobian_evals: None,
        factorizations: None,
        setup_seconds: setup,
    })
}

fn ode_solvers_rk4(sc: &Scene, dt: f64) -> Result<PeerRun, String> {
    let t0 = Instant::now();
    let rhs = OdeSolversRhs {
        ode: ParticleOde { system: &sc.system },
    };
    let y0 = ode_solvers::DVector::from_vec(initial_y(sc));
    // Rk4 takes fixed steps past t_end when dt does not divide it: round dt down to t_end / n.
    let dt = T_END / (T_END / dt).ceil();
    let mut solver = ode_solvers::Rk4::new(rhs, 0.0, y0, T_END, dt);
    let setup = t0.elapsed().as_secs_f64();
    let stats = solver.integrate().map_err(|e| e.to_string())?;
    let (ts, ys) = solver.results().get();
    let y = ys.last().ok_or("Rk4 returned no state")?;
    // peer-notes: Rk4 ends at t_end only to about 1e-13 s.
    let t_last = ts.last().copied().unwrap_or(f64::NAN);
    if (t_last - T_END).abs() > 1e-9 {
        return Err(format!("Rk4 ended at t = {t_last}, not {T_END}"));
    }
    Ok(PeerRun {
        x: y.as_slice()[..sc.system.dof()].to_vec(),
        steps: u64::from(stats.accepted_steps),
        rhs_evals: u64::from(stats.num_eval),
        jacobian_evals: None,
        factorizations: None,
        setup_seconds: setup,
    })
}

/// `out += J w` for `y' = (v, M^-1 F(x, v))`, `w = (wx, wv)`: `out_x = wv`,
/// `out_v = M^-1 (dF/dx wx + dF/dv wv)`, from timestep's exact 3x3 Jacobian blocks.
struct JacobianProduct<'a> {
    wx: &'a [f64],
    wv: &'a [f64],
    out: &'a mut [f64],
}

impl JacobianSink for JacobianProduct<'_> {
    fn add_block(&mut self, wrt: Wrt, i: usize, j: usize, block: &Matrix3<f64>) {
        let w = match wrt {
            Wrt::Position => self.wx,
            Wrt::Velocity => self.wv,
        };
        for a in 0..3 {
            let mut s = 0.0;
            for b in 0..3 {
                s += block[(a, b)] * w[3 * j + b];
            }
            self.out[3 * i + a] += s;
        }
    }
}

fn jacobian_product(system: &System, y: &[f64], t: f64, w: &[f64], out: &mut [f64]) {
    let n = system.dof();
    let (x, v) = y.split_at(n);
    let (wx, wv) = w.split_at(n);
    let (ox, ov) = out.split_at_mut(n);
    ox.copy_from_slice(wv);
    ov.fill(0.0);
    system.jacobian_at(
        x,
        v,
        t,
        &mut JacobianProduct {
            wx,
            wv,
            out: &mut *ov,
        },
    );
    for (i, &inv) in system.particles().inverse_masses().iter().enumerate() {
        for k in 0..3 {
            ov[3 * i + k] *= inv;
        }
    }
}

#[derive(Clone, Copy)]
enum DiffsolMethod {
    Tsit45,
    Bdf,
}

type M = FaerSparseMat<f64>;

fn diffsol_run(sc: &Scene, tol: f64, method: DiffsolMethod) -> Result<PeerRun, String> {
    let t0 = Instant::now();
    let system = &sc.system;
    let ode = ParticleOde { system };
    let y0 = initial_y(sc);
    let dim = y0.len();
    let (rhs_count, jv_count) = (Rc::new(Cell::new(0u64)), Rc::new(Cell::new(0u64)));
    let (rc, jc) = (rhs_count.clone(), jv_count.clone());
    let mut problem = OdeBuilder::<M>::new()
        .rtol(tol)
        .atol([tol])
        .rhs_implicit(
            move |y: &[f64], _p: &[f64], t: f64, dy: &mut [f64]| {
                rc.set(rc.get() + 1);
                ode.rhs(t, y, dy);
            },
            move |y: &[f64], _p: &[f64], t: f64, w: &[f64], out: &mut [f64]| {
                jc.set(jc.get() + 1);
                jacobian_product(system, y, t, w, out);
            },
        )
        .init(
            move |_p: &[f64], _t: f64, y: &mut [f64]| y.copy_from_slice(&y0),
            dim,
        )
        .build()
        .map_err(|e| e.to_string())?;
    // peer-notes: the default of 5000 steps is too few at tight tolerances on cloth-32.
    problem.ode_options.max_number_timesteps = 10_000_000;
    let setup = t0.elapsed().as_secs_f64();
    // Probing the sparsity counts as set-up, not as the run's Jacobian work.
    let (rhs_setup, jv_setup) = (rhs_count.get(), jv_count.get());
    let (y, steps, setups) = match method {
        DiffsolMethod::Tsit45 => {
            let mut s = problem.tsit45().map_err(|e| e.to_string())?;
            let y = solve_to_end(&mut s)?;
            (y, s.get_statistics().number_of_steps, None)
        }
        DiffsolMethod::Bdf => {
            let mut s = problem
                .bdf::<FaerSparseLU<f64>>()
                .map_err(|e| e.to_string())?;
            let y = solve_to_end(&mut s)?;
            let st = s.get_statistics();
            (
                y,
                st.number_of_steps,
                Some(st.number_of_linear_solver_setups as u64),
            )
        }
    };
    Ok(PeerRun {
        x: y[..system.dof()].to_vec(),
        steps: steps as u64,
        rhs_evals: rhs_count.get() - rhs_setup,
        jacobian_evals: matches!(method, DiffsolMethod::Bdf).then(|| jv_count.get() - jv_setup),
        factorizations: setups,
        setup_seconds: setup,
    })
}

/// Step a diffsol solver to exactly `T_END` and return the final state.
fn solve_to_end<'a, Eqn, S>(s: &mut S) -> Result<Vec<f64>, String>
where
    Eqn: diffsol::OdeEquations<T = f64> + 'a,
    S: OdeSolverMethod<'a, Eqn>,
{
    s.set_stop_time(T_END).map_err(|e| e.to_string())?;
    loop {
        match s.step().map_err(|e| e.to_string())? {
            OdeSolverStopReason::TstopReached => break,
            OdeSolverStopReason::InternalTimestep | OdeSolverStopReason::RootFound(..) => {}
        }
    }
    use diffsol::Vector;
    Ok(s.state().y.clone_as_vec())
}

/// The fastest row of `scene` from `library` side (`timestep` or a peer) reaching `error`.
fn fastest<'a>(rows: &'a [Row], scene: &str, error: f64, timestep: bool) -> Option<&'a Row> {
    rows.iter()
        .filter(|r| r.scene == scene && (r.library == "timestep") == timestep)
        .filter(|r| r.failure.is_none() && r.error.is_some_and(|e| e <= error))
        .min_by(|a, b| a.seconds.total_cmp(&b.seconds))
}

fn headline_at(rows: &[Row], scene: &str, error: f64) -> Headline {
    let ts = fastest(rows, scene, error, true);
    let peer = fastest(rows, scene, error, false);
    Headline {
        scene: scene.to_string(),
        error,
        timestep_method: ts.map(|r| r.method.clone()),
        timestep_dt: ts.and_then(|r| r.settings.strip_prefix("dt = ")?.parse().ok()),
        timestep_seconds: ts.map(|r| r.seconds),
        timestep_settings: ts.map(|r| r.settings.clone()),
        peer: peer.map(|r| format!("{} {}", r.library, r.method)),
        peer_settings: peer.map(|r| r.settings.clone()),
        peer_seconds: peer.map(|r| r.seconds),
        ratio: ts.zip(peer).map(|(t, p)| p.seconds / t.seconds),
    }
}

fn opt(v: Option<u64>) -> String {
    v.map_or("-".into(), |v| v.to_string())
}

fn markdown(o: &Output, sweeps: &[WorkPrecision]) -> String {
    let mut s = String::new();
    s.push_str("## Headline\n\n| scene | error (m) | timestep | s | fastest peer | s | ratio |\n");
    s.push_str("|---|---|---|---|---|---|---|\n");
    for h in &o.headline {
        s.push_str(&format!(
            "| {} | {:e} | {} | {} | {} | {} | {} |\n",
            h.scene,
            h.error,
            h.timestep_method
                .as_ref()
                .map_or("none reaches it".into(), |m| match h.timestep_dt {
                    Some(dt) => format!("{m} at dt = {dt:.4e}"),
                    None => format!("{m} ({})", h.timestep_settings.as_deref().unwrap_or("")),
                }),
            h.timestep_seconds.map_or("-".into(), |t| format!("{t:.4}")),
            h.peer.as_ref().map_or("none reaches it".into(), |p| {
                format!("{p} ({})", h.peer_settings.as_deref().unwrap_or(""))
            }),
            h.peer_seconds.map_or("-".into(), |t| format!("{t:.4}")),
            h.ratio.map_or("-".into(), |r| format!("{r:.2}")),
        ));
    }
    for wp in sweeps {
        s.push_str(&format!(
            "\n## {} over {} s\n\nReference: {}\n\n",
            wp.scene, wp.t_end, wp.reference.description
        ));
        s.push_str("| library | method | settings | steps | RHS evals | Jacobian evals | factorizations | seconds | set-up s | error (m) |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|\n");
        for r in o.rows.iter().filter(|r| r.scene == wp.scene) {
            let err = match (&r.failure, r.error) {
                (Some(f), _) => f.clone(),
                (None, Some(e)) if r.resolved => format!("{e:.3e}"),
                (None, Some(e)) => format!("{e:.3e} (unresolved)"),
                (None, None) => "-".into(),
            };
            s.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {:.4} | {} | {} |\n",
                r.library,
                r.method,
                r.settings,
                opt(r.steps),
                opt(r.rhs_evals),
                opt(r.jacobian_evals),
                opt(r.factorizations),
                r.seconds,
                r.setup_seconds.map_or("-".into(), |t| format!("{t:.4}")),
                err
            ));
        }
    }
    s
}
