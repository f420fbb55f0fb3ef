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
