use thiserror::Error;

/// What is wrong with a model: particles, forces or a state.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A free particle's mass is not a positive finite number.
    #[error("particle {index}: mass must be a positive finite number of kg, got {mass}")]
    InvalidMass {
        /// Particle index.
        index: usize,
        /// The offending mass.
        mass: f64,
    },
    /// A particle index is not below the particle count.
    #[error("{what}: particle index {index} is out of range (the system has {count} particles)")]
    IndexOutOfRange {
        /// What referred to the particle.
        what: String,
        /// The offending index.
        index: usize,
        /// Number of particles.
        count: usize,
    },
    /// A spring (or damper) joins a particle to itself.
    #[error("{what} {index}: joins particle {particle} to itself")]
    SelfSpring {
        /// "spring" or "damper".
        what: &'static str,
        /// Index of the spring in its force.
        index: usize,
        /// The particle.
        particle: usize,
    },
    /// A spring parameter is not a finite non-negative number.
    #[error("{what} {index}: {field} must be a finite number >= 0, got {value}")]
    InvalidParameter {
        /// "spring", "damper", "drag" or "gravity".
        what: &'static str,
        /// Index of the element in its force (0 for single-parameter forces).
        index: usize,
        /// Parameter name, with unit.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A spring with rest length > 0 has coincident ends: its direction is undefined.
    #[error("spring {index} ({i}-{j}): rest length {rest_length} > 0 but its ends coincide, so its direction is undefined")]
    CoincidentEnds {
        /// Index of the spring.
        index: usize,
        /// First particle.
        i: usize,
        /// Second particle.
        j: usize,
        /// Rest length (m).
        rest_length: f64,
    },
    /// An array does not have the length the system needs.
    #[error("{what}: expected length {expected}, found {found}")]
    DimensionMismatch {
        /// Which array.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Found length.
        found: usize,
    },
    /// A state holds NaN or infinity.
    #[error("{what}[{index}] is not finite ({value})")]
    NonFinite {
        /// Which array.
        what: &'static str,
        /// Entry index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A pinned particle was given a non-zero velocity.
    #[error("particle {index} is pinned but has non-zero velocity")]
    PinnedVelocity {
        /// Particle index.
        index: usize,
    },
    /// The system has no particles.
    #[error("the system has no particles")]
    Empty,
    /// Every particle is pinned: nothing can move.
    #[error("all {count} particles are pinned: nothing can move")]
    AllPinned {
        /// Number of particles.
        count: usize,
    },
}
