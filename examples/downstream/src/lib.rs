//! A force timestep does not have, written outside the library: wind whose direction
//! turns in the horizontal plane, pushing every free particle and dragging it towards the
//! moving air.
use timestep_model::{Force, JacobianSink, Matrix3, ModelError, Snapshot, Wrt};

/// Wind blowing along `d(t) = (cos w t, 0, sin w t)`:
/// `f_i = push d(t) + drag (speed d(t) - v_i)` on every free particle.
#[derive(Debug, Clone, PartialEq)]
pub struct Wind {
    /// Pressure force on each particle along the wind (N).
    pub push: f64,
    /// Air speed (m/s).
    pub speed: f64,
    /// Drag coefficient towards the air velocity (kg/s).
    pub drag: f64,
    /// Turning rate of the wind direction (rad/s).
    pub turn_rate: f64,
}

impl Wind {
    /// The wind direction at time `t`.
    pub fn direction(&self, t: f64) -> [f64; 3] {
        let a = self.turn_rate * t;
        [a.cos(), 0.0, a.sin()]
    }
}

impl Force for Wind {
    fn name(&self) -> &'static str {
        "wind"
    }

    fn validate(&self, _n: usize) -> Result<(), ModelError> {
        for (field, value) in [
            ("push (N)", self.push),
            ("speed (m/s)", self.speed),
            ("turn_rate (rad/s)", self.turn_rate),
        ] {
            if !value.is_finite() {
                return Err(ModelError::InvalidParameter {
                    what: "wind",
                    index: 0,
                    field,
                    value,
                });
            }
        }
        if !(self.drag.is_finite() && self.drag >= 0.0) {
            return Err(ModelError::InvalidParameter {
                what: "wind",
                index: 0,
                field: "drag (kg/s)",
                value: self.drag,
            });
        }
        Ok(())
    }

    fn add_forces(&self, s: &Snapshot, f: &mut [f64]) {
        let d = self.direction(s.t);
        for (i, m) in s.mass.iter().enumerate() {
            if m.is_finite() {
                for k in 0..3 {
                    f[3 * i + k] +=
                        self.push * d[k] + self.drag * (self.speed * d[k] - s.v[3 * i + k]);
                }
            }
        }
    }

    /// dF/dx = 0; dF/dv = -drag I on each free particle.
    fn add_jacobian(&self, s: &Snapshot, sink: &mut dyn JacobianSink) {
        let block = Matrix3::identity() * -self.drag;
        for (i, m) in s.mass.iter().enumerate() {
            if m.is_finite() {
                sink.add_block(Wrt::Velocity, i, i, &block);
            }
        }
    }

    fn jacobian_is_symmetric(&self) -> bool {
        true
    }

    fn depends_on_velocity(&self) -> bool {
        self.drag != 0.0
    }

    /// Wind can add energy: the divergence test must not treat a scene with wind as passive.
    fn is_passive(&self) -> bool {
        false
    }
}
