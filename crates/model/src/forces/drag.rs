use super::check_param;
use crate::{Force, JacobianSink, ModelError, Snapshot, Wrt};
use nalgebra::Matrix3;

/// Drag `f_i = -c v_i` on every free particle.
#[derive(Debug, Clone, PartialEq)]
pub struct Drag {
    /// Coefficient (kg/s).
    pub c: f64,
}

impl Drag {
    /// Drag with coefficient `c` (kg/s).
    pub fn new(c: f64) -> Self {
        Self { c }
    }
}

impl Force for Drag {
    fn kind(&self) -> crate::ForceKind {
        crate::ForceKind::Drag { c: self.c }
    }

    fn jacobian_is_symmetric(&self) -> bool {
        true
    }

    fn is_variational(&self) -> bool {
        true
    }

    // R = c/2 |v_i|^2 per free particle: F = -dR/dv.
    fn dissipation(&self, s: &Snapshot) -> f64 {
        let mut r = 0.0;
        for (i, &m) in s.mass.iter().enumerate() {
            if m.is_finite() {
                let v = &s.v[3 * i..3 * i + 3];
                r += 0.5 * self.c * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            }
        }
        r
    }

    fn name(&self) -> &'static str {
        "drag"
    }

    fn validate(&self, _n: usize) -> Result<(), ModelError> {
        check_param("drag", 0, "c (kg/s)", self.c)
    }

    fn add_forces(&self, s: &Snapshot, f: &mut [f64]) {
        for (i, &m) in s.mass.iter().enumerate() {
            if m.is_finite() {
                for k in 0..3 {
                    f[3 * i + k] -= self.c * s.v[3 * i + k];
                }
            }
        }
    }

    // P = sum_i f_i . v_i = -c |v_i|^2 over the free particles, from the force just added.
    fn add_forces_potential_and_power(&self, s: &Snapshot, f: &mut [f64]) -> (f64, Option<f64>) {
        let mut power = 0.0;
        for (i, &m) in s.mass.iter().enumerate() {
            if m.is_finite() {
                for k in 0..3 {
                    let fk = self.c * s.v[3 * i + k];
                    f[3 * i + k] -= fk;
                    power -= fk * s.v[3 * i + k];
                }
            }
        }
        (0.0, Some(power))
    }

    fn add_jacobian(&self, s: &Snapshot, sink: &mut dyn JacobianSink) {
        let block = Matrix3::identity() * -self.c;
        for (i, &m) in s.mass.iter().enumerate() {
            if m.is_finite() {
                sink.add_block(Wrt::Velocity, i, i, &block);
            }
        }
    }

    fn depends_on_velocity(&self) -> bool {
        true
    }
}
