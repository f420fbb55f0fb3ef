use thiserror::Error;
use timestep_model::ModelError;

/// What is wrong with a scene name, scene file or generator request.
///
/// Every message names the file (or generator), the field or line, what is wrong and the numbers.
#[derive(Error, Debug, Clone, PartialEq)]
pub enum SceneError {
    /// The name is neither a builtin scene nor a scene file.
    #[error("unknown scene `{name}`: valid scenes are {valid}")]
    UnknownScene {
        /// The name asked for.
        name: String,
        /// The valid choices, comma separated.
        valid: String,
    },
    /// The scene file cannot be read.
    #[error("{file}: cannot read the scene file: {message}")]
    Io {
        /// Path of the file.
        file: String,
        /// The operating system's reason.
        message: String,
    },
    /// Malformed TOML, a value of the wrong type or a missing required key.
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// Path (or label) of the file.
        file: String,
        /// Line, from 1.
        line: usize,
        /// Column (in characters), from 1.
        column: usize,
        /// What the TOML parser says is wrong.
        message: String,
    },
    /// A key the scene format does not have (a typo, or a key in the wrong table).
    #[error("{file}: unknown key `{key}` (valid keys there: {})", crate::file::valid_keys_for(.key))]
    UnknownKey {
        /// Path (or label) of the file.
        file: String,
        /// The key with its path, e.g. `particles[1].mas`.
        key: String,
    },
    /// A value out of its range: non-finite, negative, zero where it must be positive, ...
    #[error("{file}: {field}: {message}")]
    InvalidValue {
        /// Path (or label) of the file, or the generator.
        file: String,
        /// The field, e.g. `particles[3].mass`.
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// A `[[forces]]` entry of a kind the format does not have.
    #[error("{file}: unknown force kind `{kind}`: valid kinds are {valid}")]
    UnknownForce {
        /// Path (or label) of the file.
        file: String,
        /// The kind given.
        kind: String,
        /// The valid kinds, comma separated.
        valid: String,
    },
    /// A particle index that is not below the particle count.
    #[error("{file}: {field}: particle index {index} is out of range (the scene has {count} particles, indices 0..={})", .count.saturating_sub(1))]
    IndexOutOfRange {
        /// Path (or label) of the file.
        file: String,
        /// The field, e.g. `springs[2].particles`.
        field: String,
        /// The offending index.
        index: usize,
        /// Number of particles.
        count: usize,
    },
    /// The same unordered particle pair appears twice in one spring list.
    #[error("{file}: springs[{second}] joins particles {i} and {j}, like springs[{first}]: each pair may have one spring")]
    DuplicateSpring {
        /// Path (or label) of the file.
        file: String,
        /// Index of the first spring on the pair.
        first: usize,
        /// Index of the repeated spring.
        second: usize,
        /// One particle of the pair.
        i: usize,
        /// The other particle of the pair.
        j: usize,
    },
    /// A spring that joins a particle to itself.
    #[error("{file}: springs[{spring}].particles: joins particle {particle} to itself")]
    SelfSpring {
        /// Path (or label) of the file.
        file: String,
        /// Index of the spring.
        spring: usize,
        /// The particle.
        particle: usize,
    },
    /// A `[[faces]]` entry with fewer than 3 particles.
    #[error("{file}: faces[{face}].particles: a face needs at least 3 particles, got {count}")]
    FaceTooSmall {
        /// Path (or label) of the file.
        file: String,
        /// Index of the face.
        face: usize,
        /// Number of particles it lists.
        count: usize,
    },
    /// A `[[faces]]` entry that lists a particle twice.
    #[error("{file}: faces[{face}].particles: particle {particle} appears twice: a face visits each particle once")]
    RepeatedFaceParticle {
        /// Path (or label) of the file.
        file: String,
        /// Index of the face.
        face: usize,
        /// The repeated particle.
        particle: usize,
    },
    /// A generator asked for fewer particles per side than it needs.
    #[error("{generator}-{n}: n must be at least {min}, got {n}")]
    TooSmall {
        /// "chain" or "cloth".
        generator: &'static str,
        /// The n asked for.
        n: usize,
        /// The smallest n allowed.
        min: usize,
    },
    /// A generator asked for a scene too large for memory; refused before allocating.
    #[error("{generator}-{n}: the scene would need about {estimated_bytes} bytes, more than the limit of {limit_bytes} bytes")]
    TooLarge {
        /// "chain" or "cloth".
        generator: &'static str,
        /// The n asked for.
        n: usize,
        /// Estimated memory of the scene (bytes), from its particle and spring counts.
        estimated_bytes: u64,
        /// The limit (bytes), [`crate::MEMORY_LIMIT_BYTES`].
        limit_bytes: u64,
    },
    /// Every particle is pinned: nothing can move.
    #[error("{file}: all {count} particles are pinned: nothing can move")]
    AllPinned {
        /// Path (or label) of the file.
        file: String,
        /// Number of particles.
        count: usize,
    },
    /// The scene has no particles.
    #[error("{file}: the scene has no particles (`particles` is empty)")]
    Empty {
        /// Path (or label) of the file.
        file: String,
    },
    /// The model refused the system or state (a check this crate does not repeat).
    #[error(transparent)]
    Model(#[from] ModelError),
}
