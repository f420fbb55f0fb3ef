//! Scenes and measurements shared by the advice tests.
#![allow(dead_code)]
use timestep_scenes::{builtin, Scene};

/// The stiff-spring cloth of docs/stability.md: cloth-16 with the interior structural spring
/// between particles 119 and 120 at stiffness `k` (docs/stability.md: 5e5 N/m, 100x the rest).
pub fn stiff_spring_cloth(k: f64) -> Scene {
    let mut scene = builtin("cloth-16").unwrap();
    let idx = stiff_spring(&scene);
    scene.springs[idx].k = k;
    scene.system = scene.build_system().unwrap();
    scene
}

/// Index of the spring 119-120 in `Scene::springs`.
pub fn stiff_spring(scene: &Scene) -> usize {
    scene
        .springs
        .iter()
        .position(|s| (s.i, s.j) == (119, 120) || (s.i, s.j) == (120, 119))
        .expect("structural spring 119-120")
}

/// The power of the scene's damping forces at `state` (W, <= 0), from their definition in
/// docs/scenes.md rather than from the model's force code: each spring damper `c` on the pair
/// `i`-`j` pulls with `-c ((v_i - v_j) . u) u`, `u` the unit vector from `j` to `i`, so its power
/// is `-c ((v_i - v_j) . u)^2`; drag `c` adds `-c |v|^2` for each particle (pinned ones are at
/// rest).
pub fn damping_power(scene: &Scene, state: &timestep_model::State) -> f64 {
    use timestep_scenes::ForceSpec;
    let (x, v) = (&state.x, &state.v);
    let mut power = 0.0;
    for force in &scene.forces {
        match force {
            ForceSpec::SpringDamping(pairs) | ForceSpec::DampedSprings(pairs) => {
                for p in pairs {
                    let d: Vec<f64> = (0..3).map(|c| x[3 * p.i + c] - x[3 * p.j + c]).collect();
                    let len = d.iter().map(|a| a * a).sum::<f64>().sqrt();
                    let along: f64 = (0..3)
                        .map(|c| (v[3 * p.i + c] - v[3 * p.j + c]) * d[c] / len)
                        .sum();
                    power -= p.c * along * along;
                }
            }
            ForceSpec::Drag { c } => power -= c * v.iter().map(|a| a * a).sum::<f64>(),
            ForceSpec::Springs | ForceSpec::Gravity { .. } => {}
        }
    }
    power
}
