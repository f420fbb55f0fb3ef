use super::add3;
use crate::{Force, ModelError, Snapshot};
use nalgebra::Vector3;

/// Uniform gravity `f_i = m_i g` on every free particle.
#[derive(Debug, Clone, PartialEq)]
pub struct Gravity {
    /// Acceleration (m/s^2).
    pub g: Vector3<f64>,
}

impl Gravity {
    /// Gravity with acceleration `g` (m/s^2).
    pub fn new(g: [f64; 3]) -> Self {
        Self {
            g: Vector3::from(g),
        }
    }

    /// Standard gravity of the scenes, `(0, -9.81, 0)` m/s^2.
    pub fn standard() -> Self {
        Self::new([0.0, -9.81, 0.0])
    }
}

impl Gravity {
    /// `m g . x_i` (J): minus particle `i`'s potential energy.
    #[inline]
    fn energy_factor(&self, x: &[f64], i: usize, m: f64) -> f64 {
        m * (self.g.x * x[3 * i] + self.g.y * x[3 * i + 1] + self.g.z * x[3 * i + 2])
    }
}

impl Force for Gravity {
    fn jacobian_is_symmetric(&self) -> bool {
        true
    }

    fn is_variational(&self) -> bool {
        true
    }

    fn name(&self) -> &'static str {
        "gravity"
    }

    fn validate(&self, _n: usize) -> Result<(), ModelError> {
        for (k, &g) in self.g.iter().enumerate() {
            if !g.is_finite() {
                return Err(ModelError::NonFinite {
                    what: "gravity",
                    index: k,
                    value: g,
                });
            }
        }
        Ok(())
    }

    fn add_forces(&self, s: &Snapshot, f: &mut [f64]) {
        for (i, &m) in s.mass.iter().enumerate() {
            if m.is_finite() {
                add3(f, i, &(self.g * m));
            }
        }
    }

    fn potential_energy(&self, s: &Snapshot) -> f64 {
        // U = -sum m_i g . x_i over free particles.
        let mut u = 0.0;
        for (i, &m) in s.mass.iter().enumerate() {
            if m.is_finite() {
                u -= self.energy_factor(s.x, i, m);
            }
        }
        u
    }

    fn add_forces_and_potential(&self, s: &Snapshot, f: &mut [f64]) -> f64 {
        let mut u = 0.0;
        for (i, &m) in s.mass.iter().enumerate() {
            if m.is_finite() {
                add3(f, i, &(self.g * m));
                u -= self.energy_factor(s.x, i, m);
            }
        }
        u
    }
}
