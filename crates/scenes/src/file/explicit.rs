//! The explicit form of a scene file: `[[particles]]`, `[[springs]]` and `[[forces]]`.

use super::{scene_name, Checker, RawForce, RawParticle, RawScene, RawSpring, FORCE_KINDS};
use crate::scene::Parts;
use crate::{KnownAnswer, Scene, SceneError};
use std::collections::HashMap;
use timestep_model::{DampedPair, Spring};

/// Below this fraction of the rest length a spring's ends count as coincident (as in the model).
const COINCIDENT: f64 = 1e-12;

/// The scene of a file in the explicit form, checked field by field (in file order).
pub(super) fn convert_explicit(
    raw: RawScene,
    dt: Option<f64>,
    ck: &Checker,
) -> Result<Scene, SceneError> {
    let t_end = match raw.t_end {
        Some(t) => ck.positive("t_end", t, "s")?,
        None => return Err(ck.invalid("t_end", "missing: the end time (s) of the scene")),
    };
    let top_gravity = raw
        .gravity
        .map(|g| ck.finite3("gravity", g, "m/s^2"))
        .transpose()?;
    let known_answer = raw
        .known_answer
        .as_deref()
        .map(|k| known_answer(k, ck))
        .transpose()?;
    let particles = ParticleArrays::convert(&raw.particles.expect("explicit form"), ck)?;
    let (springs, dampers) = convert_springs(&raw.springs.unwrap_or_default(), &particles, ck)?;
    let forces = ForceEntries::convert(&raw.forces.unwrap_or_default(), top_gravity, ck)?;
    let faces = super::faces::convert_faces(&raw.faces.unwrap_or_default(), particles.len(), ck)?;

    let scene = Parts {
        name: scene_name(raw.name, ck.file),
        masses: particles.masses,
        pinned: particles.pinned,
        x: particles.x,
        v: particles.v,
        springs,
        faces,
        dampers,
        drag: forces.drag.map(|(_, c)| c),
        gravity: forces.gravity,
        t_end,
        dt,
        known_answer,
    }
    .assemble()?;
    if let Some(answer) = known_answer {
        super::check_known_answer(&scene, answer, ck)?;
    }
    Ok(scene)
}

/// The `known_answer` key: the name of a scene with a closed-form solution.
fn known_answer(k: &str, ck: &Checker) -> Result<KnownAnswer, SceneError> {
    KnownAnswer::from_scene_name(k).ok_or_else(|| {
        ck.invalid(
            "known_answer",
            format!("unknown answer `{k}`: valid answers are oscillator, damped-oscillator"),
        )
    })
}

/// The `[[particles]]` as the model's flat arrays.
struct ParticleArrays {
    masses: Vec<f64>,
    pinned: Vec<usize>,
    x: Vec<f64>,
    v: Vec<f64>,
}

impl ParticleArrays {
    /// Check every particle; at least one, and not all pinned.
    fn convert(raw: &[RawParticle], ck: &Checker) -> Result<Self, SceneError> {
        let n = raw.len();
        if n == 0 {
            return Err(SceneError::Empty {
                file: ck.file.to_string(),
            });
        }
        let mut arrays = Self {
            masses: Vec::with_capacity(n),
            pinned: Vec::new(),
            x: Vec::with_capacity(3 * n),
            v: Vec::with_capacity(3 * n),
        };
        for (i, p) in raw.iter().enumerate() {
            arrays.push(i, p, ck)?;
        }
        if arrays.pinned.len() == n {
            return Err(SceneError::AllPinned {
                file: ck.file.to_string(),
                count: n,
            });
        }
        Ok(arrays)
    }

    /// Check particle `i` and append it: a pinned particle is at rest (mass >= 0, default 0),
    /// a free one needs a mass > 0.
    fn push(&mut self, i: usize, p: &RawParticle, ck: &Checker) -> Result<(), SceneError> {
        let field = |key: &str| format!("particles[{i}].{key}");
        let pos = ck.finite3(&field("position"), p.position, "m")?;
        let vel = ck.finite3(&field("velocity"), p.velocity.unwrap_or([0.0; 3]), "m/s")?;
        let mass = if p.pinned.unwrap_or(false) {
            if vel.iter().any(|&a| a != 0.0) {
                return Err(ck.invalid(
                    field("velocity"),
                    format!(
                        "particle {i} is pinned, so its velocity must be zero, got [{}, {}, {}] m/s",
                        vel[0], vel[1], vel[2]
                    ),
                ));
            }
            self.pinned.push(i);
            match p.mass {
                Some(m) => ck.non_negative(&field("mass"), m, "kg")?,
                None => 0.0,
            }
        } else {
            match p.mass {
                Some(m) => ck.positive(&field("mass"), m, "kg")?,
                None => {
                    return Err(ck.invalid(
                        field("mass"),
                        format!("missing: particle {i} is free, so it needs a mass > 0 kg"),
                    ))
                }
            }
        };
        self.masses.push(mass);
        self.x.extend_from_slice(&pos);
        self.v.extend_from_slice(&vel);
        Ok(())
    }

    /// Number of particles.
    fn len(&self) -> usize {
        self.masses.len()
    }

    /// Position of particle `i`.
    fn position(&self, i: usize) -> [f64; 3] {
        [self.x[3 * i], self.x[3 * i + 1], self.x[3 * i + 2]]
    }
}

/// The `[[springs]]`, and the dampers of those with `damping > 0`.
fn convert_springs(
    raw: &[RawSpring],
    particles: &ParticleArrays,
    ck: &Checker,
) -> Result<(Vec<Spring>, Vec<DampedPair>), SceneError> {
    let mut springs = Vec::with_capacity(raw.len());
    let mut dampers = Vec::new();
    let mut seen: HashMap<(usize, usize), usize> = HashMap::with_capacity(raw.len());
    for (s, rs) in raw.iter().enumerate() {
        let [i, j] = check_spring_ends(s, rs, particles.len(), &seen, ck)?;
        seen.insert((i.min(j), i.max(j)), s);
        let field = |key: &str| format!("springs[{s}].{key}");
        let k = ck.non_negative(&field("k"), rs.k, "N/m")?;
        let rest = rest_length(s, rs, particles, ck)?;
        if let Some(c) = rs.damping {
            if ck.non_negative(&field("damping"), c, "kg/s")? > 0.0 {
                dampers.push(DampedPair::new(i, j, c));
            }
        }
        springs.push(Spring::new(i, j, k, rest));
    }
    Ok((springs, dampers))
}

/// The ends of spring `s`: two distinct particles of the scene, not joined by an earlier spring.
fn check_spring_ends(
    s: usize,
    rs: &RawSpring,
    n: usize,
    seen: &HashMap<(usize, usize), usize>,
    ck: &Checker,
) -> Result<[usize; 2], SceneError> {
    let [i, j] = rs.particles;
    for index in [i, j] {
        if index >= n {
            return Err(SceneError::IndexOutOfRange {
                file: ck.file.to_string(),
                field: format!("springs[{s}].particles"),
                index,
                count: n,
            });
        }
    }
    if i == j {
        return Err(SceneError::SelfSpring {
            file: ck.file.to_string(),
            spring: s,
            particle: i,
        });
    }
    if let Some(&first) = seen.get(&(i.min(j), i.max(j))) {
        return Err(SceneError::DuplicateSpring {
            file: ck.file.to_string(),
            first,
            second: s,
            i,
            j,
        });
    }
    Ok([i, j])
}

/// The rest length of spring `s` (default: the initial distance of its ends); a positive rest
/// length needs ends that do not coincide, else the spring direction is undefined.
fn rest_length(
    s: usize,
    rs: &RawSpring,
    particles: &ParticleArrays,
    ck: &Checker,
) -> Result<f64, SceneError> {
    let [i, j] = rs.particles;
    let (xi, xj) = (particles.position(i), particles.position(j));
    let d = [xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]];
    let distance = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let field = format!("springs[{s}].rest_length");
    let rest = match rs.rest_length {
        Some(l) => ck.non_negative(&field, l, "m")?,
        None => distance,
    };
    if rest > 0.0 && distance <= COINCIDENT * rest {
        return Err(ck.invalid(
            field,
            format!(
                "is {rest} m > 0 but the ends, particles {i} and {j}, coincide at [{}, {}, {}] m, \
                 so the spring direction is undefined (use rest_length = 0 or move a particle)",
                xi[0], xi[1], xi[2]
            ),
        ));
    }
    Ok(rest)
}

/// The `[[forces]]`: at most one drag, and gravity once (here or as the top-level key).
struct ForceEntries {
    /// The `[[forces]]` entry of the drag and its `c` (kg/s).
    drag: Option<(usize, f64)>,
    /// The scene's gravity (m/s^2), from the top-level key or a `[[forces]]` entry.
    gravity: Option<[f64; 3]>,
    /// The `[[forces]]` entry of the gravity, if it came from one.
    gravity_entry: Option<usize>,
}

impl ForceEntries {
    /// Check every entry in file order; `top_gravity` is the top-level `gravity` key.
    fn convert(
        raw: &[RawForce],
        top_gravity: Option<[f64; 3]>,
        ck: &Checker,
    ) -> Result<Self, SceneError> {
        let mut forces = Self {
            drag: None,
            gravity: top_gravity,
            gravity_entry: None,
        };
        for (f, rf) in raw.iter().enumerate() {
            match rf.kind.as_str() {
                "drag" => forces.add_drag(f, rf, ck)?,
                "gravity" => forces.add_gravity(f, rf, ck)?,
                other => {
                    return Err(SceneError::UnknownForce {
                        file: ck.file.to_string(),
                        kind: other.to_string(),
                        valid: FORCE_KINDS.to_string(),
                    })
                }
            }
        }
        Ok(forces)
    }

    /// Entry `f`, a drag: takes `c` only, given once.
    fn add_drag(&mut self, f: usize, rf: &RawForce, ck: &Checker) -> Result<(), SceneError> {
        let field = |key: &str| format!("forces[{f}].{key}");
        if rf.g.is_some() {
            return Err(ck.invalid(field("g"), "is not a parameter of drag (it takes c, kg/s)"));
        }
        let c = match rf.c {
            Some(c) => ck.non_negative(&field("c"), c, "kg/s")?,
            None => return Err(ck.invalid(field("c"), "missing: drag needs c (kg/s)")),
        };
        if let Some((first, _)) = self.drag {
            return Err(ck.invalid(
                field("kind"),
                format!("drag is given twice (also forces[{first}]): give one drag force"),
            ));
        }
        self.drag = Some((f, c));
        Ok(())
    }

    /// Entry `f`, a gravity: takes `g` only, given once in the whole file.
    fn add_gravity(&mut self, f: usize, rf: &RawForce, ck: &Checker) -> Result<(), SceneError> {
        let field = |key: &str| format!("forces[{f}].{key}");
        if rf.c.is_some() {
            return Err(ck.invalid(
                field("c"),
                "is not a parameter of gravity (it takes g, m/s^2)",
            ));
        }
        let g = match rf.g {
            Some(g) => ck.finite3(&field("g"), g, "m/s^2")?,
            None => return Err(ck.invalid(field("g"), "missing: gravity needs g (m/s^2)")),
        };
        if self.gravity.is_some() {
            let other = self.gravity_entry.map_or_else(
                || "the top-level `gravity` key".to_string(),
                |e| format!("forces[{e}]"),
            );
            return Err(ck.invalid(
                field("kind"),
                format!("gravity is given twice (also {other}): give it once"),
            ));
        }
        self.gravity = Some(g);
        self.gravity_entry = Some(f);
        Ok(())
    }
}
