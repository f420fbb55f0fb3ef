//! The size of a scene as the benchmark tables print it, read from the scene itself.
use timestep_scenes::Scene;

/// Particles, springs and free unknowns of a scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SceneSize {
    /// Particles, pinned ones included.
    pub particles: usize,
    /// Springs (structural, shear and bend on a cloth).
    pub springs: usize,
    /// Free unknowns: 3 per particle that is not pinned (the size of an implicit solve).
    pub free_unknowns: usize,
}

impl SceneSize {
    /// The size of `scene`.
    pub fn of(scene: &Scene) -> Self {
        Self {
            particles: scene.system.particle_count(),
            springs: scene.springs.len(),
            free_unknowns: 3 * scene.system.particles().free_count(),
        }
    }

    /// A Markdown table row `| name | particles | springs | free unknowns |` with thousands separators.
    pub fn markdown_row(&self, name: &str) -> String {
        format!(
            "| {name} | {} | {} | {} |",
            grouped(self.particles),
            grouped(self.springs),
            grouped(self.free_unknowns)
        )
    }
}

/// `n` with commas between groups of three digits (1378 -> "1,378").
pub fn grouped(n: usize) -> String {
    let digits = n.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}
