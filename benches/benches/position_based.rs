//! The targets of XPBD and projective dynamics (docs/benchmarks.md, "Frame budget"), side
//! by side in one run on cloth-64:
//! - `step/xpbd/cloth-64` (one substep, 1/600 s) against `step/symplectic-euler/cloth-64`
//!   (7e-5 s): one pass over the springs each, target <= 1.3x;
//! - `step/symplectic-euler-{1,2}t/cloth-64`: the same step in pools of 1 and 2 threads
//!   (issue 27: <= 120 us on 1 thread, <= 80 us on 2);
//! - `step/projective-dynamics-{none,chebyshev,lbfgs}/cloth-64` at 1/60 s, 10 iterations:
//!   target <= 10 ms and <= 55x `baseline/plain-loop/cloth-64`;
//! - `setup/projective-dynamics/cloth-64`: `init` and the first step (the factorization and
//!   one plain iteration), target <= 30 ms.
//! - `xpbd-substep/{scene,coloured}-{1,2}t/cloth-64`: one XPBD substep (1/600 s, one pass) in
//!   scene and coloured order on pools of 1 and 2 threads (issue 27: <= 150 us on 1 thread,
//!   <= 80 us on 2; `scene-1t` is the loop before the kernels), and with tethers
//!   (`coloured-tethers-2t`);
//! - `tether-pass/{1,2}t/cloth-64`: the tether pass alone (2 pins), target <= 15 us.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::time::Duration;
use timestep_benches::groups::baseline::plain_loop_body;
use timestep_benches::groups::position_based::{
    setup_body, step_body, tether_pass_body, xpbd_body, FRAME,
};
use timestep_benches::groups::step;
use timestep_benches::scene;
use timestep_integrators::{Acceleration, ConstraintOrder};

const SCENE: &str = "cloth-64";
const EXPLICIT_DT: f64 = 7e-5;

fn position_based(c: &mut Criterion) {
    let particles = scene(SCENE).system.particle_count() as u64;
    let mut bodies = vec![
        (
            "baseline",
            "plain-loop".to_string(),
            plain_loop_body(SCENE, EXPLICIT_DT, 2),
        ),
        (
            "step",
            "symplectic-euler".to_string(),
            step::step_body(SCENE, "symplectic-euler", EXPLICIT_DT, 2),
        ),
        (
            "step",
            "symplectic-euler-1t".to_string(),
            step::step_body_in_pool(SCENE, "symplectic-euler", EXPLICIT_DT, 2, 1),
        ),
        (
            "step",
            "symplectic-euler-2t".to_string(),
            step::step_body_in_pool(SCENE, "symplectic-euler", EXPLICIT_DT, 2, 2),
        ),
        (
            "step",
            "xpbd".to_string(),
            step::step_body(SCENE, "xpbd", FRAME / 10.0, 2),
        ),
        (
            "setup",
            "projective-dynamics".to_string(),
            setup_body(SCENE),
        ),
    ];
    for order in ConstraintOrder::ALL {
        for threads in [1, 2] {
            let id = format!("{}-{threads}t", order.as_str());
            bodies.push(("xpbd-substep", id, xpbd_body(SCENE, order, None, threads)));
        }
    }
    bodies.push((
        "xpbd-substep",
        "coloured-tethers-2t".to_string(),
        xpbd_body(SCENE, ConstraintOrder::Coloured, Some(1.0), 2),
    ));
    for threads in [1, 2] {
        let id = format!("{threads}t");
        bodies.push(("tether-pass", id, tether_pass_body(SCENE, threads)));
    }
    for accelerate in Acceleration::ALL {
        let id = format!("projective-dynamics-{}", accelerate.as_str());
        bodies.push(("step", id, step_body(SCENE, 10, accelerate)));
    }
    for (group_name, id, mut body) in bodies {
        let mut group = c.benchmark_group(group_name);
        group
            .sample_size(10)
            .measurement_time(Duration::from_secs(4))
            .throughput(Throughput::Elements(particles));
        group.bench_function(BenchmarkId::new(id, SCENE), |b| b.iter_custom(&mut body));
        group.finish();
    }
}

criterion_group!(benches, position_based);
criterion_main!(benches);
