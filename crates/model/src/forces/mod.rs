//! The forces a scene can list, one module each.

mod damped_spring;
mod drag;
mod gravity;
mod spring;
mod spring_damping;

pub use damped_spring::{DampedSpring, DampedSpringForce};
pub use drag::Drag;
pub use gravity::Gravity;
pub use spring::{Spring, SpringForce};
pub use spring_damping::{DampedPair, SpringDamping};

use nalgebra::Vector3;

/// Coordinates of particle `i` in a flat array.
#[inline]
pub(crate) fn vec3(a: &[f64], i: usize) -> Vector3<f64> {
    Vector3::new(a[3 * i], a[3 * i + 1], a[3 * i + 2])
}

/// Add `f` to particle `i` in a flat array.
#[inline]
pub(crate) fn add3(a: &mut [f64], i: usize, f: &Vector3<f64>) {
    a[3 * i] += f.x;
    a[3 * i + 1] += f.y;
    a[3 * i + 2] += f.z;
}

/// Check that a particle pair is in range and not a self-loop.
pub(crate) fn check_pair(
    what: &'static str,
    index: usize,
    i: usize,
    j: usize,
    n: usize,
) -> Result<(), crate::ModelError> {
    for p in [i, j] {
        if p >= n {
            return Err(crate::ModelError::IndexOutOfRange {
                what: format!("{what} {index}"),
                index: p,
                count: n,
            });
        }
    }
    if i == j {
        return Err(crate::ModelError::SelfSpring {
            what,
            index,
            particle: i,
        });
    }
    Ok(())
}

/// Check that a parameter is finite and non-negative.
pub(crate) fn check_param(
    what: &'static str,
    index: usize,
    field: &'static str,
    value: f64,
) -> Result<(), crate::ModelError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(crate::ModelError::InvalidParameter {
            what,
            index,
            field,
            value,
        })
    }
}
