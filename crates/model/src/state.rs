use crate::ModelError;

/// Positions and velocities of `n` particles (flat, `3n` each) at time `t` (s).
/// `Default` is the empty state at t = 0.
#[derive(Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct State {
    /// Positions (m), `x[3 i + k]` is coordinate `k` of particle `i`.
    pub x: Vec<f64>,
    /// Velocities (m/s), laid out like `x`.
    pub v: Vec<f64>,
    /// Time (s).
    pub t: f64,
}

impl Clone for State {
    fn clone(&self) -> Self {
        Self {
            x: self.x.clone(),
            v: self.v.clone(),
            t: self.t,
        }
    }

    /// Reuses the buffers: no allocation when the lengths match (integrators rely on it).
    fn clone_from(&mut self, source: &Self) {
        self.x.clone_from(&source.x);
        self.v.clone_from(&source.v);
        self.t = source.t;
    }
}

impl State {
    /// A state from positions and velocities at t = 0; lengths must match and be a multiple of 3.
    pub fn new(x: Vec<f64>, v: Vec<f64>) -> Result<Self, ModelError> {
        if x.len() % 3 != 0 {
            return Err(ModelError::DimensionMismatch {
                what: "positions (a multiple of 3)",
                expected: x.len() / 3 * 3,
                found: x.len(),
            });
        }
        if v.len() != x.len() {
            return Err(ModelError::DimensionMismatch {
                what: "velocities",
                expected: x.len(),
                found: v.len(),
            });
        }
        Ok(Self { x, v, t: 0.0 })
    }

    /// A state at rest (zero velocities) at t = 0.
    pub fn at_rest(x: Vec<f64>) -> Result<Self, ModelError> {
        let v = vec![0.0; x.len()];
        Self::new(x, v)
    }

    /// Number of particles.
    pub fn particle_count(&self) -> usize {
        self.x.len() / 3
    }

    /// True when every position, velocity and the time are finite.
    pub fn is_finite(&self) -> bool {
        self.t.is_finite()
            && self.x.iter().all(|a| a.is_finite())
            && self.v.iter().all(|a| a.is_finite())
    }

    /// Position of particle `i`.
    pub fn position(&self, i: usize) -> [f64; 3] {
        [self.x[3 * i], self.x[3 * i + 1], self.x[3 * i + 2]]
    }

    /// Velocity of particle `i`.
    pub fn velocity(&self, i: usize) -> [f64; 3] {
        [self.v[3 * i], self.v[3 * i + 1], self.v[3 * i + 2]]
    }
}
