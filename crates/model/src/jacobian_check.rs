use crate::{DenseJacobian, Force, Snapshot, Wrt};

/// Largest discrepancies between a force's Jacobian blocks and central finite differences.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JacobianCheck {
    /// Largest |analytic - numeric| over `dF/dx`, relative to max(1, largest |entry|).
    pub dfdx_error: f64,
    /// Largest |analytic - numeric| over `dF/dv`, relative to max(1, largest |entry|).
    pub dfdv_error: f64,
}

impl JacobianCheck {
    /// The larger of the two errors.
    pub fn max_error(&self) -> f64 {
        self.dfdx_error.max(self.dfdv_error)
    }
}

/// Compare `force`'s Jacobian blocks at `s` with central differences of step `h` (m, m/s).
///
/// Dense (`(3n)^2` memory): meant for checking a force on a small system.
///
/// ```
/// use timestep_model::{check_force_jacobian, Snapshot, Spring, SpringForce};
/// let force = SpringForce::new(vec![Spring::new(0, 1, 10.0, 0.5)]);
/// let x = [0.0, 0.0, 0.0, 1.0, 0.2, -0.1];
/// let v = [0.0; 6];
/// let mass = [1.0, 1.0];
/// let s = Snapshot { x: &x, v: &v, t: 0.0, mass: &mass };
/// assert!(check_force_jacobian(&force, &s, 1e-6).max_error() < 1e-6);
/// ```
pub fn check_force_jacobian(force: &dyn Force, s: &Snapshot, h: f64) -> JacobianCheck {
    let dim = s.x.len();
    let mut analytic = DenseJacobian::zeros(dim / 3);
    force.add_jacobian(s, &mut analytic);
    let mut x = s.x.to_vec();
    let mut v = s.v.to_vec();
    let mut fp = vec![0.0; dim];
    let mut fm = vec![0.0; dim];
    let mut errors = [0.0f64; 2];
    for (w, wrt) in [Wrt::Position, Wrt::Velocity].into_iter().enumerate() {
        let mut scale = 1.0f64;
        let mut worst = 0.0f64;
        for c in 0..dim {
            let target = if wrt == Wrt::Position { &mut x } else { &mut v };
            let orig = target[c];
            target[c] = orig + h;
            fp.fill(0.0);
            force.add_forces(&Snapshot { x: &x, v: &v, ..*s }, &mut fp);
            let target = if wrt == Wrt::Position { &mut x } else { &mut v };
            target[c] = orig - h;
            fm.fill(0.0);
            force.add_forces(&Snapshot { x: &x, v: &v, ..*s }, &mut fm);
            let target = if wrt == Wrt::Position { &mut x } else { &mut v };
            target[c] = orig;
            for r in 0..dim {
                let numeric = (fp[r] - fm[r]) / (2.0 * h);
                let exact = analytic.get(wrt, r, c);
                scale = scale.max(exact.abs());
                worst = worst.max((exact - numeric).abs());
            }
        }
        errors[w] = worst / scale;
    }
    JacobianCheck {
        dfdx_error: errors[0],
        dfdv_error: errors[1],
    }
}
