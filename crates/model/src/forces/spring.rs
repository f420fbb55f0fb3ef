use super::{add3, check_pair, check_param, vec3};
use crate::{Force, JacobianSink, ModelError, Snapshot, Wrt};
use nalgebra::Matrix3;

/// Below this fraction of the rest length, a spring's ends count as coincident.
const COINCIDENT: f64 = 1e-12;

/// One Hookean spring between particles `i` and `j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spring {
    /// First particle.
    pub i: usize,
    /// Second particle.
    pub j: usize,
    /// Stiffness (N/m).
    pub k: f64,
    /// Rest length (m); 0 gives the linear spring `f_i = -k (x_i - x_j)`.
    pub rest_length: f64,
}

impl Spring {
    /// A spring `i`-`j` with stiffness `k` (N/m) and rest length (m).
    pub fn new(i: usize, j: usize, k: f64, rest_length: f64) -> Self {
        Self {
            i,
            j,
            k,
            rest_length,
        }
    }

    /// Force on `i` and the block `B = d f_i / d x_i` for separation `d = x_i - x_j`.
    ///
    /// L > 0: `f_i = -k (|d| - L) d^`, `B = -k [(1 - L/|d|) I + (L/|d|) d^ d^T]`.
    /// L = 0: `f_i = -k d`, `B = -k I`. Coincident ends with L > 0: zero force and block.
    #[inline]
    pub fn force_and_block(
        &self,
        d: &nalgebra::Vector3<f64>,
    ) -> (nalgebra::Vector3<f64>, Matrix3<f64>) {
        if self.rest_length == 0.0 {
            return (-self.k * d, Matrix3::identity() * -self.k);
        }
        let l = d.norm();
        if l <= COINCIDENT * self.rest_length {
            return (nalgebra::Vector3::zeros(), Matrix3::zeros());
        }
        let u = d / l;
        let f = -self.k * (l - self.rest_length) * u;
        let ratio = self.rest_length / l;
        let block = (Matrix3::identity() * (1.0 - ratio) + u * u.transpose() * ratio) * -self.k;
        (f, block)
    }
}

impl Spring {
    /// Force on `i`, `-k (|d| - L) d / |d|`, and the spring's energy `U = k/2 (|d| - L)^2`
    /// (J; `k/2 |d|^2` for L = 0) for separation `d = x_i - x_j`, in one pass; the energy
    /// has the bits of [`energy`](Self::energy). This is the force `add_forces` adds.
    #[inline]
    pub fn force_and_energy(&self, d: &nalgebra::Vector3<f64>) -> (nalgebra::Vector3<f64>, f64) {
        if self.rest_length == 0.0 {
            return (-self.k * d, 0.5 * self.k * d.norm_squared());
        }
        let l = d.norm();
        let e = l - self.rest_length;
        let energy = 0.5 * self.k * (e * e);
        if l <= COINCIDENT * self.rest_length {
            return (nalgebra::Vector3::zeros(), energy);
        }
        // -k e d^ as one division and a scale of d (not three divisions for d^).
        (d * (-self.k * e / l), energy)
    }

    /// The spring's energy `U = k/2 (|d| - L)^2` (J; `k/2 |d|^2` for L = 0).
    #[inline]
    pub fn energy(&self, d: &nalgebra::Vector3<f64>) -> f64 {
        if self.rest_length == 0.0 {
            0.5 * self.k * d.norm_squared()
        } else {
            let e = d.norm() - self.rest_length;
            0.5 * self.k * (e * e)
        }
    }

    /// The block `-k [max(0, 1 - L/|d|) (I - d^ d^T) + d^ d^T]`: the exact block with the
    /// transverse stiffness of a compressed spring clamped to zero (negative semidefinite).
    #[inline]
    pub fn definite_block(&self, d: &nalgebra::Vector3<f64>) -> Matrix3<f64> {
        if self.rest_length == 0.0 {
            return Matrix3::identity() * -self.k;
        }
        let l = d.norm();
        if l <= COINCIDENT * self.rest_length {
            return Matrix3::zeros();
        }
        // -k [t I + (1 - t) d d^T / |d|^2] with t = max(0, 1 - L/|d|): one division.
        let inv = 1.0 / l;
        let transverse = (1.0 - self.rest_length * inv).max(0.0);
        let mut block = d * d.transpose() * (-self.k * (1.0 - transverse) * (inv * inv));
        for a in 0..3 {
            block[(a, a)] -= self.k * transverse;
        }
        block
    }
}

/// A set of Hookean springs with rest lengths (one force for many springs).
#[derive(Debug, Clone, PartialEq)]
pub struct SpringForce {
    /// The springs.
    pub springs: Vec<Spring>,
}

impl SpringForce {
    /// A force made of these springs.
    pub fn new(springs: Vec<Spring>) -> Self {
        Self { springs }
    }
}

impl Force for SpringForce {
    fn kind(&self) -> crate::ForceKind {
        crate::ForceKind::Springs(self.springs.clone())
    }

    fn jacobian_is_symmetric(&self) -> bool {
        true
    }

    fn is_variational(&self) -> bool {
        true
    }

    // Compressed springs (|d| < L) have a positive transverse stiffness: clamp it to 0.
    fn add_definite_jacobian(&self, st: &Snapshot, sink: &mut dyn JacobianSink) {
        for s in &self.springs {
            let d = vec3(st.x, s.i) - vec3(st.x, s.j);
            sink.add_pair(Wrt::Position, s.i, s.j, &s.definite_block(&d));
        }
    }

    fn name(&self) -> &'static str {
        "spring"
    }

    fn validate(&self, n: usize) -> Result<(), ModelError> {
        for (idx, s) in self.springs.iter().enumerate() {
            check_pair("spring", idx, s.i, s.j, n)?;
            check_param("spring", idx, "k (N/m)", s.k)?;
            check_param("spring", idx, "rest_length (m)", s.rest_length)?;
        }
        Ok(())
    }

    fn validate_positions(&self, x: &[f64]) -> Result<(), ModelError> {
        for (idx, s) in self.springs.iter().enumerate() {
            if s.rest_length > 0.0 {
                let d = vec3(x, s.i) - vec3(x, s.j);
                if d.norm() <= COINCIDENT * s.rest_length {
                    return Err(ModelError::CoincidentEnds {
                        index: idx,
                        i: s.i,
                        j: s.j,
                        rest_length: s.rest_length,
                    });
                }
            }
        }
        Ok(())
    }

    fn add_forces(&self, st: &Snapshot, f: &mut [f64]) {
        for s in &self.springs {
            let d = vec3(st.x, s.i) - vec3(st.x, s.j);
            let (fi, _) = s.force_and_energy(&d);
            add3(f, s.i, &fi);
            add3(f, s.j, &-fi);
        }
    }

    fn add_forces_and_potential(&self, st: &Snapshot, f: &mut [f64]) -> f64 {
        let mut u = 0.0;
        for s in &self.springs {
            let d = vec3(st.x, s.i) - vec3(st.x, s.j);
            let (fi, e) = s.force_and_energy(&d);
            add3(f, s.i, &fi);
            add3(f, s.j, &-fi);
            u += e;
        }
        u
    }

    fn add_jacobian(&self, st: &Snapshot, sink: &mut dyn JacobianSink) {
        for s in &self.springs {
            let d = vec3(st.x, s.i) - vec3(st.x, s.j);
            let (_, b) = s.force_and_block(&d);
            sink.add_pair(Wrt::Position, s.i, s.j, &b);
        }
    }

    fn potential_energy(&self, st: &Snapshot) -> f64 {
        let mut u = 0.0;
        for s in &self.springs {
            u += s.energy(&(vec3(st.x, s.i) - vec3(st.x, s.j)));
        }
        u
    }

    fn spring_stiffnesses(&self) -> Vec<(usize, usize, f64)> {
        self.springs.iter().map(|s| (s.i, s.j, s.k)).collect()
    }
}
