use super::{add3, check_pair, check_param, vec3};
use crate::{DampedPair, Force, ForceKind, JacobianSink, ModelError, Snapshot, Spring, Wrt};
use nalgebra::{Matrix3, Vector3};
use std::sync::OnceLock;
use timestep_kernels::{damped_terms, DampedSpringKernel, SpringArrays};

// Below this fraction of the rest length, a spring's ends count as coincident (as in
// `SpringForce` and the kernel).
use timestep_kernels::COINCIDENT;

/// One Hookean spring with a damper of coefficient `c` (kg/s) on its own pair; `c = 0` for a
/// spring without damper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DampedSpring {
    /// The spring.
    pub spring: Spring,
    /// Damping along the spring (kg/s).
    pub c: f64,
}

impl DampedSpring {
    /// A spring `i`-`j` of stiffness `k` (N/m) and rest length (m) with damping `c` (kg/s).
    pub fn new(i: usize, j: usize, k: f64, rest_length: f64, c: f64) -> Self {
        Self {
            spring: Spring::new(i, j, k, rest_length),
            c,
        }
    }

    /// The force on `i`, as `f_i = s d`, for separation `d = x_i - x_j`, relative velocity
    /// `vr = v_i - v_j` and `l2 = |d|^2`: the factor `s`, the spring's energy (J, the bits of
    /// [`Spring::energy`]) and the damping power `-c (vr . d^)^2` (W), with `|d|` and `1/|d|`
    /// computed once for stiffness and damping.
    #[inline(always)]
    fn terms(&self, d: &Vector3<f64>, vr: &Vector3<f64>) -> (f64, f64, f64) {
        let Spring { k, rest_length, .. } = self.spring;
        damped_terms([d.x, d.y, d.z], [vr.x, vr.y, vr.z], k, rest_length, self.c)
    }

    /// The exact blocks `d f_i / d x_i` (stiffness plus the damper's position block) and
    /// `d f_i / d v_i = -c d^ d^T`, for separation `d` and relative velocity `vr`.
    #[inline]
    fn blocks(&self, d: &Vector3<f64>, vr: &Vector3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
        let Spring {
            k,
            rest_length: rest,
            ..
        } = self.spring;
        let l = d.norm();
        if rest == 0.0 || l <= COINCIDENT * rest {
            // -k I for L = 0; zero for coincident ends (no direction).
            let bx = if rest == 0.0 {
                Matrix3::identity() * -k
            } else {
                Matrix3::zeros()
            };
            let (dx, dv) = damper_blocks(self.c, d, l, vr);
            return (bx + dx, dv);
        }
        let u = d / l;
        let uu = u * u.transpose();
        let ratio = rest / l;
        let bx = (Matrix3::identity() * (1.0 - ratio) + uu * ratio) * -k;
        if self.c == 0.0 {
            return (bx, Matrix3::zeros());
        }
        // d f_i / d x_i of the damper: -c/l [u (P vr)^T + (u . vr) P], P = I - u u^T.
        let proj = Matrix3::identity() - uu;
        let dx = (u * (proj * vr).transpose() + proj * vr.dot(&u)) * (-self.c / l);
        (bx + dx, uu * -self.c)
    }

    /// The negative-semidefinite blocks: [`Spring::definite_block`] and the damper's
    /// `-c d^ d^T` (its asymmetric position block dropped, as `SpringDamping` does).
    #[inline]
    fn definite_blocks(&self, d: &Vector3<f64>) -> (Matrix3<f64>, Matrix3<f64>) {
        let Spring {
            k,
            rest_length: rest,
            ..
        } = self.spring;
        let l = d.norm();
        let inv = if l == 0.0 { 0.0 } else { 1.0 / l };
        let dd = d * d.transpose();
        let bx = if rest == 0.0 {
            Matrix3::identity() * -k
        } else if l <= COINCIDENT * rest {
            Matrix3::zeros()
        } else {
            // -k [t I + (1 - t) d d^T / |d|^2] with t = max(0, 1 - L/|d|).
            let transverse = (1.0 - rest * inv).max(0.0);
            let mut b = dd * (-k * (1.0 - transverse) * (inv * inv));
            for a in 0..3 {
                b[(a, a)] -= k * transverse;
            }
            b
        };
        (bx, dd * (-self.c * (inv * inv)))
    }
}

/// A damper's blocks `d f_i / d x_i` and `d f_i / d v_i` (the formulas of `SpringDamping`) for
/// separation `d` of length `l` and relative velocity `vr`; zero when the ends coincide.
#[inline]
fn damper_blocks(
    c: f64,
    d: &Vector3<f64>,
    l: f64,
    vr: &Vector3<f64>,
) -> (Matrix3<f64>, Matrix3<f64>) {
    if l == 0.0 || c == 0.0 {
        return (Matrix3::zeros(), Matrix3::zeros());
    }
    let u = d / l;
    let proj = Matrix3::identity() - u * u.transpose();
    let bx = (u * (proj * vr).transpose() + proj * vr.dot(&u)) * (-c / l);
    (bx, u * u.transpose() * -c)
}

/// Hookean springs each with the damper on its own pair, evaluated in one pass per pair: the
/// direction is computed once for the stiffness, the damping, the potential energy and the
/// damping power. Same physics as a [`SpringForce`](crate::SpringForce) and a
/// [`SpringDamping`](crate::SpringDamping) on the same pairs, to round-off.
///
/// The forces, energy and power go through timestep-kernels' [`DampedSpringKernel`] (the
/// springs in structure-of-arrays order, each particle's incident springs, per-spring
/// buffers): built from `springs` at the force's first validation or evaluation
/// (`System::add_force` validates) and kept from then on, with
/// the bits of a plain loop over `springs` in order. A force inside a
/// [`System`](crate::System) cannot change. A force you evaluate yourself: edit `springs`
/// before its first evaluation, or evaluate a `clone()` (a clone builds its kernel afresh);
/// an evaluation that finds a kernel of another spring or particle count runs the plain loop.
#[derive(Debug)]
pub struct DampedSpringForce {
    /// The damped springs.
    pub springs: Vec<DampedSpring>,
    /// The kernel of `springs`, built at the first evaluation.
    kernel: OnceLock<DampedSpringKernel>,
}

impl Clone for DampedSpringForce {
    fn clone(&self) -> Self {
        Self::new(self.springs.clone())
    }
}

impl PartialEq for DampedSpringForce {
    fn eq(&self, other: &Self) -> bool {
        self.springs == other.springs
    }
}

impl DampedSpringForce {
    /// A force made of these damped springs.
    pub fn new(springs: Vec<DampedSpring>) -> Self {
        Self {
            springs,
            kernel: OnceLock::new(),
        }
    }

    /// The springs in structure-of-arrays order.
    pub fn spring_arrays(&self) -> SpringArrays {
        let mut arrays = SpringArrays::default();
        for s in &self.springs {
            let Spring {
                i,
                j,
                k,
                rest_length,
            } = s.spring;
            arrays.push(i, j, k, rest_length, s.c);
        }
        arrays
    }

    /// The kernel over `n` particles, built at the first call; `None` when the one built
    /// earlier is of another spring or particle count (`springs` edited since).
    fn kernel(&self, n: usize) -> Option<&DampedSpringKernel> {
        let kernel = self
            .kernel
            .get_or_init(|| DampedSpringKernel::new(self.spring_arrays(), n));
        (kernel.particles() == n && kernel.springs().len() == self.springs.len()).then_some(kernel)
    }

    /// `springs` with `dampers` fused, when every damper sits on the pair of its own spring
    /// (either order) and the dampers follow the springs' order; springs without damper get
    /// `c = 0`. `None` otherwise (a damper off the springs, two on one spring, another order).
    pub fn fuse(springs: &[Spring], dampers: &[DampedPair]) -> Option<Self> {
        let mut rest = dampers.iter().peekable();
        let fused = springs
            .iter()
            .map(|s| {
                let same_pair =
                    |p: &&DampedPair| (p.i, p.j) == (s.i, s.j) || (p.j, p.i) == (s.i, s.j);
                let c = rest.next_if(same_pair).map_or(0.0, |p| p.c);
                DampedSpring { spring: *s, c }
            })
            .collect();
        rest.peek().is_none().then(|| Self::new(fused))
    }

    /// The springs, in order.
    pub fn spring_list(&self) -> Vec<Spring> {
        self.springs.iter().map(|s| s.spring).collect()
    }

    /// The dampers: one per spring of nonzero `c`, in the springs' order.
    pub fn damper_list(&self) -> Vec<DampedPair> {
        self.springs
            .iter()
            .filter(|s| s.c != 0.0)
            .map(|s| DampedPair::new(s.spring.i, s.spring.j, s.c))
            .collect()
    }

    /// One pass over the pairs: adds the forces to `f` and returns the potential energy (J)
    /// and the damping power (W), through the kernel (the plain loop when `springs` changed
    /// after the kernel was built).
    #[inline(always)]
    fn pass<const LEDGER: bool>(&self, st: &Snapshot, f: &mut [f64]) -> (f64, f64) {
        match self.kernel(st.mass.len()) {
            Some(kernel) if LEDGER => kernel.add_forces_energy_and_power(st.x, st.v, f),
            Some(kernel) => {
                kernel.add_forces(st.x, st.v, f);
                (0.0, 0.0)
            }
            None => self.plain_pass(st, f),
        }
    }

    /// The plain loop over `springs` in order: each spring's force added to both ends.
    fn plain_pass(&self, st: &Snapshot, f: &mut [f64]) -> (f64, f64) {
        let (mut u, mut power) = (0.0, 0.0);
        for s in &self.springs {
            let (i, j) = (s.spring.i, s.spring.j);
            let d = vec3(st.x, i) - vec3(st.x, j);
            let vr = vec3(st.v, i) - vec3(st.v, j);
            let (scale, e, p) = s.terms(&d, &vr);
            let fi = d * scale;
            add3(f, i, &fi);
            add3(f, j, &-fi);
            u += e;
            power += p;
        }
        (u, power)
    }
}

impl Force for DampedSpringForce {
    fn name(&self) -> &'static str {
        "damped-spring"
    }

    fn kind(&self) -> ForceKind {
        ForceKind::DampedSprings {
            springs: self.spring_list(),
            dampers: self.damper_list(),
        }
    }

    fn validate(&self, n: usize) -> Result<(), ModelError> {
        for (idx, s) in self.springs.iter().enumerate() {
            check_pair("spring", idx, s.spring.i, s.spring.j, n)?;
            check_param("spring", idx, "k (N/m)", s.spring.k)?;
            check_param("spring", idx, "rest_length (m)", s.spring.rest_length)?;
        }
        for (idx, s) in self.springs.iter().filter(|s| s.c != 0.0).enumerate() {
            check_param("damper", idx, "c (kg/s)", s.c)?;
        }
        // Valid springs: build the kernel now (`System::add_force`), not in the first step.
        self.kernel(n);
        Ok(())
    }

    fn validate_positions(&self, x: &[f64]) -> Result<(), ModelError> {
        for (idx, s) in self.springs.iter().enumerate() {
            let Spring {
                i, j, rest_length, ..
            } = s.spring;
            if rest_length > 0.0 {
                let d = vec3(x, i) - vec3(x, j);
                if d.norm() <= COINCIDENT * rest_length {
                    return Err(ModelError::CoincidentEnds {
                        index: idx,
                        i,
                        j,
                        rest_length,
                    });
                }
            }
        }
        Ok(())
    }

    fn add_forces(&self, st: &Snapshot, f: &mut [f64]) {
        self.pass::<false>(st, f);
    }

    fn add_forces_and_potential(&self, st: &Snapshot, f: &mut [f64]) -> f64 {
        self.pass::<true>(st, f).0
    }

    fn add_forces_potential_and_power(&self, st: &Snapshot, f: &mut [f64]) -> (f64, Option<f64>) {
        let (u, power) = self.pass::<true>(st, f);
        (u, Some(power))
    }

    // The damping alone, as `SpringDamping::add_forces` computes it (through the kernel: the
    // same operations, four springs a register).
    fn add_damping_forces(&self, st: &Snapshot, f: &mut [f64]) {
        if let Some(kernel) = self.kernel(st.mass.len()) {
            return kernel.add_damping_forces(st.x, st.v, f);
        }
        for s in self.springs.iter().filter(|s| s.c != 0.0) {
            let (i, j) = (s.spring.i, s.spring.j);
            let d = vec3(st.x, i) - vec3(st.x, j);
            let l = d.norm();
            if l == 0.0 {
                continue;
            }
            let vr = vec3(st.v, i) - vec3(st.v, j);
            let fi = d * (-s.c * (vr.dot(&d) / l) / l);
            add3(f, i, &fi);
            add3(f, j, &-fi);
        }
    }

    // Per pair: the position block (stiffness and damping summed) and the velocity block
    // together (springs without damper report none: the sequence depends on the parameters
    // only).
    fn add_jacobian(&self, st: &Snapshot, sink: &mut dyn JacobianSink) {
        for s in &self.springs {
            let (i, j) = (s.spring.i, s.spring.j);
            let d = vec3(st.x, i) - vec3(st.x, j);
            let vr = vec3(st.v, i) - vec3(st.v, j);
            let (bx, bv) = s.blocks(&d, &vr);
            if s.c != 0.0 {
                sink.add_damped_pair(i, j, &bx, &bv);
            } else {
                sink.add_pair(Wrt::Position, i, j, &bx);
            }
        }
    }

    fn add_definite_jacobian(&self, st: &Snapshot, sink: &mut dyn JacobianSink) {
        for s in &self.springs {
            let (i, j) = (s.spring.i, s.spring.j);
            let d = vec3(st.x, i) - vec3(st.x, j);
            let (bx, bv) = s.definite_blocks(&d);
            if s.c != 0.0 {
                sink.add_damped_pair(i, j, &bx, &bv);
            } else {
                sink.add_pair(Wrt::Position, i, j, &bx);
            }
        }
    }

    // The dampers' blocks alone, as `SpringDamping::add_jacobian` reports them.
    fn add_damping_jacobian(&self, st: &Snapshot, sink: &mut dyn JacobianSink) {
        for s in self.springs.iter().filter(|s| s.c != 0.0) {
            let (i, j) = (s.spring.i, s.spring.j);
            let d = vec3(st.x, i) - vec3(st.x, j);
            let vr = vec3(st.v, i) - vec3(st.v, j);
            let (bx, bv) = damper_blocks(s.c, &d, d.norm(), &vr);
            sink.add_pair(Wrt::Position, i, j, &bx);
            sink.add_pair(Wrt::Velocity, i, j, &bv);
        }
    }

    // R = c/2 (vr . d^)^2 per damped spring.
    fn dissipation(&self, st: &Snapshot) -> f64 {
        let mut r = 0.0;
        for s in self.springs.iter().filter(|s| s.c != 0.0) {
            let (i, j) = (s.spring.i, s.spring.j);
            let d = vec3(st.x, i) - vec3(st.x, j);
            let l = d.norm();
            if l > 0.0 {
                let vr = vec3(st.v, i) - vec3(st.v, j);
                r += 0.5 * s.c * (vr.dot(&d) / l).powi(2);
            }
        }
        r
    }

    fn potential_energy(&self, st: &Snapshot) -> f64 {
        if let Some(kernel) = self.kernel(st.mass.len()) {
            return kernel.potential_energy(st.x);
        }
        let mut u = 0.0;
        for s in &self.springs {
            u += s
                .spring
                .energy(&(vec3(st.x, s.spring.i) - vec3(st.x, s.spring.j)));
        }
        u
    }

    // The damper's position block is not symmetric when the ends move apart.
    fn jacobian_is_symmetric(&self) -> bool {
        self.springs.iter().all(|s| s.c == 0.0)
    }

    // As `SpringDamping`: damping whose R depends on x is not claimed to be variational.
    fn is_variational(&self) -> bool {
        self.springs.iter().all(|s| s.c == 0.0)
    }

    fn depends_on_velocity(&self) -> bool {
        self.springs.iter().any(|s| s.c != 0.0)
    }

    fn spring_stiffnesses(&self) -> Vec<(usize, usize, f64)> {
        self.springs
            .iter()
            .map(|s| (s.spring.i, s.spring.j, s.spring.k))
            .collect()
    }

    fn damper_coefficients(&self) -> Vec<(usize, usize, f64)> {
        self.damper_list().iter().map(|p| (p.i, p.j, p.c)).collect()
    }
}
