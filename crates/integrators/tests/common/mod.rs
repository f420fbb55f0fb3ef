//! The `oscillator` scene of scenes.md, built by hand (the integrators crate does not use scenes).
#![allow(dead_code)]
use timestep_integrators::{simulate, Integrator, RunOptions, RunSummary};
use timestep_model::{Drag, Particles, Spring, SpringForce, State, System};

/// p0 pinned at the origin, p1 of mass m at (1,0,0) on a linear spring k, optional drag c.
pub fn oscillator(k: f64, c: f64, m: f64) -> (System, State) {
    let mut system = System::new(Particles::new(vec![m, m], &[0]).unwrap());
    system
        .add_force(SpringForce::new(vec![Spring::new(0, 1, k, 0.0)]))
        .unwrap();
    if c > 0.0 {
        system.add_force(Drag::new(c)).unwrap();
    }
    let state = State::at_rest(vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0]).unwrap();
    (system, state)
}

/// Run `method` on the unit oscillator to `t_end`; returns the final state and summary.
pub fn run_oscillator(method: &dyn Integrator, dt: f64, t_end: f64) -> (State, RunSummary) {
    let (system, mut state) = oscillator(1.0, 0.0, 1.0);
    let mut stepper = method.init(&system).unwrap();
    let options = RunOptions {
        dt,
        t_end,
        energy_scale: Some(0.5),
        max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
    };
    let summary = simulate(
        &system,
        stepper.as_mut(),
        &mut state,
        &options,
        &mut |_, _| {},
    )
    .unwrap();
    (state, summary)
}

/// Run `method` on `scene` from its initial state to `t_end`, with the scene's energy scale.
pub fn run_scene(
    scene: &timestep_scenes::Scene,
    method: &dyn Integrator,
    dt: f64,
) -> (State, RunSummary) {
    let mut stepper = method.init(&scene.system).unwrap();
    let mut state = scene.initial.clone();
    let options = RunOptions {
        dt,
        t_end: scene.t_end,
        energy_scale: Some(scene.energy_scale()),
        max_steps: timestep_integrators::DEFAULT_MAX_STEPS,
    };
    let summary = simulate(
        &scene.system,
        stepper.as_mut(),
        &mut state,
        &options,
        &mut |_, _| {},
    )
    .unwrap();
    (state, summary)
}

/// Least-squares slope of log(error) against log(dt).
pub fn observed_order(dts: &[f64], errors: &[f64]) -> f64 {
    let xs: Vec<f64> = dts.iter().map(|d| d.ln()).collect();
    let ys: Vec<f64> = errors.iter().map(|e| e.ln()).collect();
    let n = xs.len() as f64;
    let mx = xs.iter().sum::<f64>() / n;
    let my = ys.iter().sum::<f64>() / n;
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

/// Position error of particle 1 at t against x1 = (cos t, 0, 0).
pub fn oscillator_error(state: &State) -> f64 {
    let t = state.t;
    let e = [state.x[3] - t.cos(), state.x[4], state.x[5]];
    (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt()
}

/// `initial` after `steps` default linearized backward Euler steps of `dt`: a large `dt` damps
/// a cloth nearly to rest in few steps (the method's numerical damping).
pub fn settled(system: &System, initial: &State, steps: usize, dt: f64) -> State {
    let mut stepper = timestep_integrators::LinearizedBackwardEuler::default()
        .init(system)
        .unwrap();
    let mut state = initial.clone();
    for _ in 0..steps {
        stepper.step(system, &mut state, dt).unwrap();
    }
    state
}
