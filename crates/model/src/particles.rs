use crate::ModelError;

/// Per-particle masses; pinned particles have infinite mass (inverse mass 0).
#[derive(Debug, Clone, PartialEq)]
pub struct Particles {
    mass: Vec<f64>,
    inv_mass: Vec<f64>,
}

impl Particles {
    /// Particles with the given masses (kg); the listed indices are pinned (their mass is ignored).
    ///
    /// Errors: a free particle with a mass that is not positive and finite, a pin index out of range.
    pub fn new(masses: Vec<f64>, pinned: &[usize]) -> Result<Self, ModelError> {
        let n = masses.len();
        if n == 0 {
            return Err(ModelError::Empty);
        }
        let mut is_pinned = vec![false; n];
        for &p in pinned {
            if p >= n {
                return Err(ModelError::IndexOutOfRange {
                    what: "pinned particle".into(),
                    index: p,
                    count: n,
                });
            }
            is_pinned[p] = true;
        }
        let mut mass = masses;
        let mut inv_mass = vec![0.0; n];
        for i in 0..n {
            if is_pinned[i] {
                mass[i] = f64::INFINITY;
            } else if !(mass[i].is_finite() && mass[i] > 0.0) {
                return Err(ModelError::InvalidMass {
                    index: i,
                    mass: mass[i],
                });
            } else {
                inv_mass[i] = 1.0 / mass[i];
            }
        }
        Ok(Self { mass, inv_mass })
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.mass.len()
    }

    /// True when there are no particles (never, for a constructed value).
    pub fn is_empty(&self) -> bool {
        self.mass.is_empty()
    }

    /// Masses (kg); `f64::INFINITY` for pinned particles.
    pub fn masses(&self) -> &[f64] {
        &self.mass
    }

    /// Inverse masses (1/kg); 0 for pinned particles.
    pub fn inverse_masses(&self) -> &[f64] {
        &self.inv_mass
    }

    /// True when particle `i` is pinned.
    pub fn is_pinned(&self, i: usize) -> bool {
        self.inv_mass[i] == 0.0
    }

    /// Number of free (not pinned) particles.
    pub fn free_count(&self) -> usize {
        self.inv_mass.iter().filter(|&&w| w > 0.0).count()
    }

    /// Indices of the pinned particles, ascending.
    pub fn pinned(&self) -> Vec<usize> {
        (0..self.len()).filter(|&i| self.is_pinned(i)).collect()
    }
}
