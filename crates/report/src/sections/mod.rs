//! The sections of the page, one module each; each returns its summary and its HTML.
pub mod energy;
pub mod failures;
pub mod frame_budget;
pub mod ledger;
pub mod methods;
pub mod replay;
pub mod stability;
pub mod stable_dt;
pub mod work_precision;

use crate::{Plan, Progress, ReportError};
use std::path::Path;
use timestep_integrators::Integrator;
use timestep_scenes::Scene;

/// The ids of the page's sections, in page order (each is an `<section id=...>`).
pub const SECTION_IDS: [&str; 10] = [
    "methods",
    "stability",
    "stable-dt",
    "work-precision",
    "frame-budget",
    "energy",
    "phase-portrait",
    "failures",
    "ledger",
    "replay",
];

/// One section of the page.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Its id (one of [`SECTION_IDS`]).
    pub id: &'static str,
    /// Its heading.
    pub title: String,
    /// Its body.
    pub html: String,
}

/// What every section needs.
pub struct Context<'a> {
    /// The report directory.
    pub out: &'a Path,
    /// Scenes and settings.
    pub plan: &'a Plan,
    /// Every method, in registry order.
    pub methods: &'a [Box<dyn Integrator>],
    /// Progress bars.
    pub progress: Progress,
}

impl Context<'_> {
    /// How every chart draws a method (`timestep_stability::method_look`, as the CLI's charts).
    pub fn look(&self, method: &str) -> timestep_charts::Look {
        timestep_stability::method_look(method)
    }

    /// The opening sentence of a section that runs the registry's methods only: how many,
    /// and that the error-controlled pairs are left out (they choose their own steps).
    pub fn fixed_step_methods(&self) -> String {
        format!(
            "The {} fixed-step methods; the pairs ({}) choose their own steps.",
            self.methods.len(),
            timestep_integrators::pair_names().join(", ")
        )
    }

    /// Path of a file in the report directory.
    pub fn file(&self, name: &str) -> std::path::PathBuf {
        self.out.join(name)
    }
}

/// A standard scene by name.
pub fn scene(name: &str) -> Result<Scene, ReportError> {
    timestep_scenes::builtin(name).map_err(|source| ReportError::Scene {
        name: name.to_string(),
        source,
    })
}
