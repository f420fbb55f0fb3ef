use nalgebra::Matrix3;

/// Which derivative a Jacobian block is: with respect to positions or velocities.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Wrt {
    /// `dF/dx` (N/m), the stiffness.
    Position,
    /// `dF/dv` (N s/m), the damping.
    Velocity,
}

/// Receives 3x3 Jacobian blocks: `block` = d F_i / d (x or v)_j.
pub trait JacobianSink {
    /// Add `block` to the (i, j) block of `dF/dx` or `dF/dv`.
    fn add_block(&mut self, wrt: Wrt, i: usize, j: usize, block: &Matrix3<f64>);

    /// Add the four blocks of a two-particle force whose `f_i` depends on `x_i - x_j` (or
    /// `v_i - v_j`) and `f_j = -f_i`, given `block = d f_i / d (x or v)_i`: `+block` at
    /// `(i, i)` and `(j, j)`, `-block` at `(i, j)` and `(j, i)`. `block` need not be
    /// symmetric. The default makes the four [`add_block`](Self::add_block) calls in the order
    /// ii, ij, ji, jj; a sink may override it to write the pair in one pass (the tangent
    /// assembler of the implicit methods does).
    fn add_pair(&mut self, wrt: Wrt, i: usize, j: usize, block: &Matrix3<f64>) {
        let nb = -block;
        self.add_block(wrt, i, i, block);
        self.add_block(wrt, i, j, &nb);
        self.add_block(wrt, j, i, &nb);
        self.add_block(wrt, j, j, block);
    }

    /// The position and velocity blocks of one pair reported together (a spring and the
    /// damper on its pair, [`DampedSpringForce`](crate::DampedSpringForce)): the same as
    /// [`add_pair`](Self::add_pair) with `Position` and `position`, then with `Velocity` and
    /// `velocity`, which is the default and the sequence a sink sees; a sink may write both
    /// into their common slots in one pass (the tangent assembler does).
    fn add_damped_pair(
        &mut self,
        i: usize,
        j: usize,
        position: &Matrix3<f64>,
        velocity: &Matrix3<f64>,
    ) {
        self.add_pair(Wrt::Position, i, j, position);
        self.add_pair(Wrt::Velocity, i, j, velocity);
    }

    /// A pair whose block is zero at this state, reported to keep the sequence of blocks the
    /// same for every state (the `Force` contract). Default: [`add_pair`](Self::add_pair)
    /// with zeros; a sink may skip the arithmetic.
    fn add_zero_pair(&mut self, wrt: Wrt, i: usize, j: usize) {
        self.add_pair(wrt, i, j, &Matrix3::zeros());
    }
}

/// Dense `3n x 3n` Jacobians, for tests and small systems.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseJacobian {
    /// Dimension `3n`.
    pub dim: usize,
    /// `dF/dx`, row-major.
    pub dfdx: Vec<f64>,
    /// `dF/dv`, row-major.
    pub dfdv: Vec<f64>,
}

impl DenseJacobian {
    /// Zero Jacobians for `n` particles.
    pub fn zeros(n: usize) -> Self {
        let dim = 3 * n;
        Self {
            dim,
            dfdx: vec![0.0; dim * dim],
            dfdv: vec![0.0; dim * dim],
        }
    }

    /// Entry (r, c) of `dF/dx` or `dF/dv`.
    pub fn get(&self, wrt: Wrt, r: usize, c: usize) -> f64 {
        match wrt {
            Wrt::Position => self.dfdx[r * self.dim + c],
            Wrt::Velocity => self.dfdv[r * self.dim + c],
        }
    }
}

impl JacobianSink for DenseJacobian {
    fn add_block(&mut self, wrt: Wrt, i: usize, j: usize, block: &Matrix3<f64>) {
        let dim = self.dim;
        let m = match wrt {
            Wrt::Position => &mut self.dfdx,
            Wrt::Velocity => &mut self.dfdv,
        };
        for a in 0..3 {
            for b in 0..3 {
                m[(3 * i + a) * dim + 3 * j + b] += block[(a, b)];
            }
        }
    }
}
