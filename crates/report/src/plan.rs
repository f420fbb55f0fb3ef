//! What the report runs: the scenes, steps and sizes of the full and the quick report.
use timestep_stability::MeasureOptions;

/// The scenes and settings of one report.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// `"full"` or `"quick"`.
    pub mode: &'static str,
    /// Scene of the per-step cost column (`cloth-32`; `cloth-8` when quick).
    pub cost_scene: &'static str,
    /// Step (s) at which the per-step cost is timed, the same for every method.
    pub cost_dt: f64,
    /// Timed steps per method (the median is reported).
    pub cost_steps: usize,
    /// The chain scene (`chain-16`; `chain-8` when quick).
    pub chain: &'static str,
    /// The cloth scene (`cloth-16`; `cloth-6` when quick).
    pub cloth: &'static str,
    /// The cloth of the frame-budget table (`cloth-32`, where the methods differ; `cloth-6`
    /// when quick).
    pub budget_cloth: &'static str,
    /// Step (s) of the energy charts on `oscillator` (and of the phase portrait).
    pub oscillator_dt: f64,
    /// Step (s) of the energy chart on `pendulum`.
    pub pendulum_dt: f64,
    /// Step (s) of "where methods fail" and of the replay: 1/60 s.
    pub frame_dt: f64,
    /// Options of the stable-dt measurements.
    pub measure: MeasureOptions,
    /// The ledger runs at this fraction of symplectic Euler's measured limit on each scene.
    pub ledger_fraction: f64,
}

impl Plan {
    /// The default report (under 2 minutes in release on 2 cores so far; CI's log records it).
    pub fn full() -> Self {
        Self {
            mode: "full",
            cost_scene: "cloth-32",
            cost_dt: 1e-4,
            cost_steps: 21,
            chain: "chain-16",
            cloth: "cloth-16",
            budget_cloth: "cloth-32",
            oscillator_dt: 0.1,
            pendulum_dt: 0.005,
            frame_dt: 1.0 / 60.0,
            measure: MeasureOptions::default(),
            ledger_fraction: 0.8,
        }
    }

    /// The quick report for tests (8-10 s in the dev profile on 2 cores; CI's log records it): smaller chain and cloth,
    /// shorter stable-dt horizons.
    pub fn quick() -> Self {
        Self {
            mode: "quick",
            cost_scene: "cloth-8",
            cost_steps: 5,
            chain: "chain-8",
            cloth: "cloth-6",
            budget_cloth: "cloth-6",
            measure: MeasureOptions {
                periods: 50.0,
                ..MeasureOptions::default()
            },
            ..Self::full()
        }
    }

    /// The scenes of the stable-dt table.
    pub fn stable_scenes(&self) -> [&'static str; 5] {
        [
            "oscillator",
            "damped-oscillator",
            "pendulum",
            self.chain,
            self.cloth,
        ]
    }

    /// The flags that reproduce this plan's report.
    pub fn flag(&self) -> &'static str {
        if self.mode == "quick" {
            " --quick"
        } else {
            ""
        }
    }
}
