use crate::scene::Parts;
use crate::{KnownAnswer, Scene, SceneError};
use timestep_model::{DampedPair, Spring};

/// Largest scene (bytes, estimated) a generator builds: 4 GiB.
pub const MEMORY_LIMIT_BYTES: u64 = 4 << 30;

/// Estimated bytes per particle: state x and v, masses, inverse masses, with headroom.
const BYTES_PER_PARTICLE: u128 = 128;
/// Estimated bytes per spring: the scene's list, the spring force's copy, its damper, with headroom.
const BYTES_PER_SPRING: u128 = 128;

/// Stiffness (N/m) of the chain and cloth springs.
const GENERATOR_K: f64 = 5000.0;
/// Spring damping (kg/s) of the chain and cloth springs.
const GENERATOR_C: f64 = 0.5;

/// The standard gravity of the scenes (m/s^2).
pub const STANDARD_GRAVITY: [f64; 3] = [0.0, -9.81, 0.0];

/// Optional replacements for a generator's defaults; `Default` replaces nothing.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GeneratorOverrides {
    /// Spring stiffness (N/m), >= 0; default 5000.
    pub k: Option<f64>,
    /// Spring damping (kg/s) on every spring, >= 0 (0 means no damping force); default 0.5.
    pub c: Option<f64>,
    /// End time (s), > 0; default 2 (chain) or 1 (cloth).
    pub t_end: Option<f64>,
    /// Gravity (m/s^2), finite (all zero means no gravity force); default (0, -9.81, 0).
    pub gravity: Option<[f64; 3]>,
}

/// The generator scenes: name, smallest n.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Generator {
    Chain,
    Cloth,
}

impl Generator {
    pub(crate) fn from_kind(kind: &str) -> Option<Self> {
        match kind {
            "chain" => Some(Generator::Chain),
            "cloth" => Some(Generator::Cloth),
            _ => None,
        }
    }

    pub(crate) fn kind(self) -> &'static str {
        match self {
            Generator::Chain => "chain",
            Generator::Cloth => "cloth",
        }
    }

    fn min_n(self) -> usize {
        match self {
            Generator::Chain => 2,
            Generator::Cloth => 3,
        }
    }

    /// Particle and spring counts for side `n`, saturating.
    fn counts(self, n: usize) -> (u128, u128) {
        let n = n as u128;
        let m1 = n.saturating_sub(1);
        match self {
            Generator::Chain => (n, m1),
            Generator::Cloth => {
                let structural = 2u128.saturating_mul(n).saturating_mul(m1);
                let shear = 2u128.saturating_mul(m1).saturating_mul(m1);
                let bend = 2u128.saturating_mul(n).saturating_mul(n.saturating_sub(2));
                (
                    n.saturating_mul(n),
                    structural.saturating_add(shear).saturating_add(bend),
                )
            }
        }
    }

    fn default_t_end(self) -> f64 {
        match self {
            Generator::Chain => 2.0,
            Generator::Cloth => 1.0,
        }
    }
}

/// Estimated memory (bytes) of a scene with this many particles and springs.
pub fn estimate_bytes(particles: u128, springs: u128) -> u128 {
    particles
        .saturating_mul(BYTES_PER_PARTICLE)
        .saturating_add(springs.saturating_mul(BYTES_PER_SPRING))
}

/// Check the generator size and overrides; `file` and `prefix` name where they came from.
fn check_request(
    gen: Generator,
    n: usize,
    o: &GeneratorOverrides,
    file: &str,
    prefix: &str,
) -> Result<(), SceneError> {
    let invalid = |field: &str, message: String| SceneError::InvalidValue {
        file: file.to_string(),
        field: format!("{prefix}{field}"),
        message,
    };
    for (field, value, unit) in [("k", o.k, "N/m"), ("c", o.c, "kg/s")] {
        if let Some(v) = value {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(
                    field,
                    format!("must be a finite number >= 0 {unit}, got {v}"),
                ));
            }
        }
    }
    if let Some(t) = o.t_end {
        if !(t.is_finite() && t > 0.0) {
            return Err(invalid(
                "t_end",
                format!("must be a finite number > 0 s, got {t}"),
            ));
        }
    }
    if let Some(g) = o.gravity {
        if let Some(k) = g.iter().position(|a| !a.is_finite()) {
            return Err(invalid(
                "gravity",
                format!(
                    "component {k} must be a finite number of m/s^2, got {}",
                    g[k]
                ),
            ));
        }
    }
    let min = gen.min_n();
    if n < min {
        return Err(SceneError::TooSmall {
            generator: gen.kind(),
            n,
            min,
        });
    }
    let (particles, springs) = gen.counts(n);
    let estimated = estimate_bytes(particles, springs);
    if estimated > MEMORY_LIMIT_BYTES as u128 {
        return Err(SceneError::TooLarge {
            generator: gen.kind(),
            n,
            estimated_bytes: u64::try_from(estimated).unwrap_or(u64::MAX),
            limit_bytes: MEMORY_LIMIT_BYTES,
        });
    }
    Ok(())
}

/// Build a generator scene after checking `n` and the overrides.
pub(crate) fn generate(
    gen: Generator,
    n: usize,
    o: &GeneratorOverrides,
    file: &str,
    prefix: &str,
) -> Result<Scene, SceneError> {
    check_request(gen, n, o, file, prefix)?;
    let k = o.k.unwrap_or(GENERATOR_K);
    let c = o.c.unwrap_or(GENERATOR_C);
    let mut parts = match gen {
        Generator::Chain => chain_parts(n, k),
        Generator::Cloth => cloth_parts(n, k),
    };
    if c > 0.0 {
        parts.dampers = parts
            .springs
            .iter()
            .map(|s| DampedPair::new(s.i, s.j, c))
            .collect();
    }
    parts.gravity = Some(o.gravity.unwrap_or(STANDARD_GRAVITY));
    parts.t_end = o.t_end.unwrap_or(gen.default_t_end());
    parts.assemble()
}

/// Parts of `chain-n` without damping, gravity or t_end.
fn chain_parts(n: usize, k: f64) -> Parts {
    let segments = (n - 1) as f64;
    let mut x = vec![0.0; 3 * n];
    for i in 0..n {
        x[3 * i] = i as f64 / segments;
    }
    let rest = 1.0 / segments;
    let springs = (0..n - 1).map(|i| Spring::new(i, i + 1, k, rest)).collect();
    Parts {
        name: format!("chain-{n}"),
        masses: vec![1.0 / n as f64; n],
        pinned: vec![0],
        v: vec![0.0; 3 * n],
        x,
        springs,
        faces: Vec::new(),
        dampers: Vec::new(),
        drag: None,
        gravity: None,
        t_end: 0.0,
        dt: None,
        known_answer: None,
    }
}

/// Parts of `cloth-n` without damping, gravity or t_end.
fn cloth_parts(n: usize, k: f64) -> Parts {
    let h = 1.0 / (n - 1) as f64;
    let p = |i: usize, j: usize| i + n * j;
    let count = n * n;
    let mut x = vec![0.0; 3 * count];
    for j in 0..n {
        for i in 0..n {
            x[3 * p(i, j)] = i as f64 * h;
            x[3 * p(i, j) + 2] = j as f64 * h;
        }
    }
    let diagonal = h * std::f64::consts::SQRT_2;
    let bend = 2.0 * h;
    let mut springs = Vec::with_capacity(2 * n * (n - 1) + 2 * (n - 1) * (n - 1) + 2 * n * (n - 2));
    // Structural: to (i+1, j), then to (i, j+1).
    for j in 0..n {
        for i in 0..n - 1 {
            springs.push(Spring::new(p(i, j), p(i + 1, j), k, h));
        }
    }
    for j in 0..n - 1 {
        for i in 0..n {
            springs.push(Spring::new(p(i, j), p(i, j + 1), k, h));
        }
    }
    // Shear: (i, j)-(i+1, j+1) and (i+1, j)-(i, j+1) per cell.
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            springs.push(Spring::new(p(i, j), p(i + 1, j + 1), k, diagonal));
            springs.push(Spring::new(p(i + 1, j), p(i, j + 1), k, diagonal));
        }
    }
    // Bend: to (i+2, j), then to (i, j+2).
    for j in 0..n {
        for i in 0..n - 2 {
            springs.push(Spring::new(p(i, j), p(i + 2, j), k, bend));
        }
    }
    for j in 0..n - 2 {
        for i in 0..n {
            springs.push(Spring::new(p(i, j), p(i, j + 2), k, bend));
        }
    }
    Parts {
        name: format!("cloth-{n}"),
        masses: vec![1.0 / (n * n) as f64; count],
        pinned: vec![0, n - 1],
        v: vec![0.0; 3 * count],
        x,
        springs,
        faces: cloth_faces(n),
        dampers: Vec::new(),
        drag: None,
        gravity: None,
        t_end: 0.0,
        dt: None,
        known_answer: None,
    }
}

/// The quads of `cloth-n`, one per cell, rows of cells (i, j) with i fastest: (i, j),
/// (i, j+1), (i+1, j+1), (i+1, j), counter-clockwise seen from +y (the normal points up).
fn cloth_faces(n: usize) -> Vec<Vec<usize>> {
    let p = |i: usize, j: usize| i + n * j;
    let mut faces = Vec::with_capacity((n - 1) * (n - 1));
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            faces.push(vec![p(i, j), p(i, j + 1), p(i + 1, j + 1), p(i + 1, j)]);
        }
    }
    faces
}

/// `chain-n`: a rope of `n` particles along x from a pinned end (see docs/scenes.md).
///
/// ```
/// let s = timestep_scenes::chain(16, &Default::default()).unwrap();
/// assert_eq!((s.particle_count(), s.springs.len(), s.t_end), (16, 15, 2.0));
/// ```
pub fn chain(n: usize, overrides: &GeneratorOverrides) -> Result<Scene, SceneError> {
    generate(
        Generator::Chain,
        n,
        overrides,
        &format!("chain-{n} generator"),
        "",
    )
}

/// `cloth-n`: an n x n cloth in the xz plane pinned at two corners (see docs/scenes.md).
///
/// ```
/// let s = timestep_scenes::cloth(64, &Default::default()).unwrap();
/// assert_eq!((s.particle_count(), s.springs.len(), s.free_dof()), (4096, 23938, 12282));
/// ```
pub fn cloth(n: usize, overrides: &GeneratorOverrides) -> Result<Scene, SceneError> {
    generate(
        Generator::Cloth,
        n,
        overrides,
        &format!("cloth-{n} generator"),
        "",
    )
}

/// One free particle of 1 kg on a spring to a pinned one; `damped` adds drag c = 0.1.
fn oscillator(damped: bool) -> Scene {
    let parts = Parts {
        name: if damped {
            "damped-oscillator"
        } else {
            "oscillator"
        }
        .to_string(),
        masses: vec![1.0, 1.0],
        pinned: vec![0],
        x: vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        v: vec![0.0; 6],
        springs: vec![Spring::new(0, 1, 1.0, 0.0)],
        faces: Vec::new(),
        dampers: Vec::new(),
        drag: damped.then_some(0.1),
        gravity: None,
        t_end: 10.0,
        dt: None,
        known_answer: Some(if damped {
            KnownAnswer::DampedOscillator
        } else {
            KnownAnswer::Oscillator
        }),
    };
    parts
        .assemble()
        .expect("the oscillator scenes are valid by construction")
}

/// A stiff spring pendulum: k = 1e4 N/m, L = 1 m, 1 kg, under gravity.
fn pendulum() -> Scene {
    Parts {
        name: "pendulum".to_string(),
        masses: vec![1.0, 1.0],
        pinned: vec![0],
        x: vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
        v: vec![0.0; 6],
        springs: vec![Spring::new(0, 1, 1e4, 1.0)],
        faces: Vec::new(),
        dampers: Vec::new(),
        drag: None,
        gravity: Some(STANDARD_GRAVITY),
        t_end: 5.0,
        dt: None,
        known_answer: None,
    }
    .assemble()
    .expect("the pendulum scene is valid by construction")
}

/// Names of the builtin scenes; `chain-N` and `cloth-N` stand for any N (N >= 2 and N >= 3).
pub fn builtin_names() -> Vec<&'static str> {
    vec![
        "oscillator",
        "damped-oscillator",
        "pendulum",
        "chain-N",
        "cloth-N",
    ]
}

/// The valid builtin names as one string for messages.
pub(crate) fn valid_builtins() -> String {
    "oscillator, damped-oscillator, pendulum, chain-N (N >= 2), cloth-N (N >= 3)".to_string()
}

/// A builtin scene by name: `oscillator`, `damped-oscillator`, `pendulum`, `chain-N`, `cloth-N`.
///
/// ```
/// let s = timestep_scenes::builtin("pendulum").unwrap();
/// assert_eq!(s.gravity(), Some([0.0, -9.81, 0.0]));
/// assert!(timestep_scenes::builtin("chain-1").is_err()); // too small
/// ```
pub fn builtin(name: &str) -> Result<Scene, SceneError> {
    match name {
        "oscillator" => return Ok(oscillator(false)),
        "damped-oscillator" => return Ok(oscillator(true)),
        "pendulum" => return Ok(pendulum()),
        _ => {}
    }
    for gen in [Generator::Chain, Generator::Cloth] {
        let Some(digits) = name
            .strip_prefix(gen.kind())
            .and_then(|r| r.strip_prefix('-'))
        else {
            continue;
        };
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            break;
        }
        // All digits: a number too large for usize is certainly too large a scene.
        let n = digits.parse::<usize>().unwrap_or(usize::MAX);
        return generate(gen, n, &GeneratorOverrides::default(), name, "");
    }
    Err(SceneError::UnknownScene {
        name: name.to_string(),
        valid: valid_builtins(),
    })
}
