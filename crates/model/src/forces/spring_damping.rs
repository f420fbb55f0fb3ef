use super::{add3, check_pair, check_param, vec3};
use crate::{Force, JacobianSink, ModelError, Snapshot, Wrt};
use nalgebra::Matrix3;

/// One damper along the line between particles `i` and `j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DampedPair {
    /// First particle.
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// Coefficient (kg/s).
    pub c: f64,
}

impl DampedPair {
    /// A damper `i`-`j` with coefficient `c` (kg/s).
    pub fn new(i: usize, j: usize, c: f64) -> Self {
        Self { i, j, c }
    }
}

/// Spring damping along each spring: `f_i = -c ((v_i - v_j) . d^) d^`, `f_j = -f_i`.
#[derive(Debug, Clone, PartialEq)]
pub struct SpringDamping {
    /// The dampers.
    pub dampers: Vec<DampedPair>,
}

impl SpringDamping {
    /// A force made of these dampers.
    pub fn new(dampers: Vec<DampedPair>) -> Self {
        Self { dampers }
    }
}

impl Force for SpringDamping {
    fn kind(&self) -> crate::ForceKind {
        crate::ForceKind::Dampers(self.dampers.clone())
    }

    // dF/dx = -c/l [u (P v_r)^T + (u . v_r) P] is not symmetric when the ends move apart.
    fn jacobian_is_symmetric(&self) -> bool {
        false
    }

    // F = -dR/dv holds, but R depends on x through d^: the incremental potential of an
    // implicit step would then differ from the residual's integral by h^2 dR/dx, enough to
    // stall a line search near the root. So spring damping does not claim to be variational.
    fn is_variational(&self) -> bool {
        false
    }

    // R = c/2 ((v_i - v_j) . d^)^2 per damper: F = -dR/dv at fixed x.
    fn dissipation(&self, st: &Snapshot) -> f64 {
        let mut r = 0.0;
        for p in &self.dampers {
            let d = vec3(st.x, p.i) - vec3(st.x, p.j);
            let l = d.norm();
            if l > 0.0 {
                let vr = vec3(st.v, p.i) - vec3(st.v, p.j);
                r += 0.5 * p.c * (vr.dot(&d) / l).powi(2);
            }
        }
        r
    }

    // Drops the asymmetric dF/dx term (as Baraff & Witkin 1998 do); dF/dv = -c u u^T is
    // already negative semidefinite. The position blocks stay in the sequence as zeros.
    fn add_definite_jacobian(&self, st: &Snapshot, sink: &mut dyn JacobianSink) {
        let zero = Matrix3::zeros();
        for p in &self.dampers {
            let d = vec3(st.x, p.i) - vec3(st.x, p.j);
            let l = d.norm();
            let bv = if l == 0.0 {
                zero
            } else {
                let u = d * (1.0 / l);
                u * u.transpose() * -p.c
            };
            sink.add_zero_pair(Wrt::Position, p.i, p.j);
            sink.add_pair(Wrt::Velocity, p.i, p.j, &bv);
        }
    }

    fn name(&self) -> &'static str {
        "spring-damping"
    }

    fn validate(&self, n: usize) -> Result<(), ModelError> {
        for (idx, p) in self.dampers.iter().enumerate() {
            check_pair("damper", idx, p.i, p.j, n)?;
            check_param("damper", idx, "c (kg/s)", p.c)?;
        }
        Ok(())
    }

    fn add_forces(&self, st: &Snapshot, f: &mut [f64]) {
        for p in &self.dampers {
            let d = vec3(st.x, p.i) - vec3(st.x, p.j);
            let l = d.norm();
            if l == 0.0 {
                continue; // direction undefined: no damping force
            }
            let vr = vec3(st.v, p.i) - vec3(st.v, p.j);
            // -c (v_r . d^) d^ = -c ((v_r . d) / |d|) / |d| d: two scalar divisions instead
            // of three for d^ (and no |d|^2, which could overflow where |d| does not).
            let fi = d * (-p.c * (vr.dot(&d) / l) / l);
            add3(f, p.i, &fi);
            add3(f, p.j, &-fi);
        }
    }

    // P = f_i . v_i + f_j . v_j = f_i . (v_i - v_j) = -c s^2 per damper, s = v_r . d^ (the
    // force's own factor): one multiply-add more than `add_forces`, whose bits f_i keeps
    // ((-c) s = -(c s) exactly).
    fn add_forces_potential_and_power(&self, st: &Snapshot, f: &mut [f64]) -> (f64, Option<f64>) {
        let mut power = 0.0;
        for p in &self.dampers {
            let d = vec3(st.x, p.i) - vec3(st.x, p.j);
            let l = d.norm();
            if l == 0.0 {
                continue;
            }
            let vr = vec3(st.v, p.i) - vec3(st.v, p.j);
            let speed = vr.dot(&d) / l;
            let cs = p.c * speed;
            let fi = d * (-cs / l);
            add3(f, p.i, &fi);
            add3(f, p.j, &-fi);
            power -= cs * speed;
        }
        (0.0, Some(power))
    }

    fn add_jacobian(&self, st: &Snapshot, sink: &mut dyn JacobianSink) {
        for p in &self.dampers {
            let d = vec3(st.x, p.i) - vec3(st.x, p.j);
            let l = d.norm();
            let (bx, bv) = if l == 0.0 {
                (Matrix3::zeros(), Matrix3::zeros())
            } else {
                let u = d / l;
                let vr = vec3(st.v, p.i) - vec3(st.v, p.j);
                let proj = Matrix3::identity() - u * u.transpose();
                // d f_i / d x_i = -c/l [u (P v_r)^T + (u . v_r) P]   (P = I - u u^T)
                let bx = (u * (proj * vr).transpose() + proj * vr.dot(&u)) * (-p.c / l);
                // d f_i / d v_i = -c u u^T
                let bv = u * u.transpose() * -p.c;
                (bx, bv)
            };
            sink.add_pair(Wrt::Position, p.i, p.j, &bx);
            sink.add_pair(Wrt::Velocity, p.i, p.j, &bv);
        }
    }

    fn depends_on_velocity(&self) -> bool {
        true
    }

    fn damper_coefficients(&self) -> Vec<(usize, usize, f64)> {
        self.dampers.iter().map(|p| (p.i, p.j, p.c)).collect()
    }
}
