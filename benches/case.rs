//! One benchmark case: its id within a group, and a body that times repetitions of the
//! measured work, set up on first use (so a filtered-out case costs nothing).
use std::time::Duration;

/// Times `iters` repetitions of a benchmark's work and returns the time spent in them
/// (criterion's `iter_custom` contract; untimed set-up and restarts are left out).
pub type Body = Box<dyn FnMut(u64) -> Duration>;

/// A benchmark case of a group, e.g. `rk4/cloth-16` in group `step`.
pub struct Case {
    /// Id within the group: `{method}/{scene}`, with the dt where the group names it.
    pub id: String,
    /// Particles of the scene, criterion's throughput unit (elements).
    pub particles: u64,
    setup: Option<Box<dyn FnOnce() -> Body>>,
    body: Option<Body>,
}

impl Case {
    /// A case whose `setup` (untimed, run once on the first call of [`Case::run`]) builds the body.
    pub fn new(id: String, particles: u64, setup: impl FnOnce() -> Body + 'static) -> Self {
        Self {
            id,
            particles,
            setup: Some(Box::new(setup)),
            body: None,
        }
    }

    /// Time `iters` repetitions (setting the case up first if this is the first call).
    pub fn run(&mut self, iters: u64) -> Duration {
        if self.body.is_none() {
            let setup = self
                .setup
                .take()
                .expect("a case without body has its setup");
            self.body = Some(setup());
        }
        let body = self.body.as_mut().expect("set up above");
        body(iters)
    }
}

/// A combination a group leaves out, and why (printed by the bench, listed in docs/benchmarks.md).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Skipped {
    /// Id the case would have had.
    pub id: String,
    /// Why it is left out.
    pub reason: String,
}

/// The cases of one criterion group and the combinations it skips.
pub struct Group {
    /// Criterion group name (`step`, `at_stable_dt`, `dt_limit`).
    pub name: &'static str,
    /// Cases to measure, in order.
    pub cases: Vec<Case>,
    /// Combinations left out.
    pub skipped: Vec<Skipped>,
    /// Samples per case (criterion's minimum is 10).
    pub sample_size: usize,
    /// Measurement time per case (full runs; the quick variant shortens it).
    pub measurement: Duration,
    /// Flat sampling (the same iteration count per sample) for cases that take seconds.
    pub flat: bool,
}

impl Group {
    /// Run every case once with `iters` repetitions, untimed use (the tests' smoke run).
    pub fn run_each_once(&mut self, iters: u64) {
        for case in &mut self.cases {
            case.run(iters);
        }
    }
}
