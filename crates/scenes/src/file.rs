//! The TOML scene-file format (documented key by key in docs/scenes.md).

mod explicit;
mod faces;

use crate::generators::{generate, valid_builtins, Generator, GeneratorOverrides};
use crate::{builtin, KnownAnswer, Scene, SceneError};
use explicit::convert_explicit;
use serde::Deserialize;
use std::path::Path;

const TOP_KEYS: &[&str] = &[
    "name",
    "t_end",
    "dt",
    "gravity",
    "known_answer",
    "particles",
    "springs",
    "forces",
    "faces",
    "generator",
];
const PARTICLE_KEYS: &[&str] = &["position", "velocity", "mass", "pinned"];
const SPRING_KEYS: &[&str] = &["particles", "k", "rest_length", "damping"];
const FORCE_KEYS: &[&str] = &["kind", "c", "g"];
const FACE_KEYS: &[&str] = &["particles"];
const GENERATOR_KEYS: &[&str] = &["kind", "n", "k", "c", "t_end", "gravity"];
/// Kinds of `[[forces]]` entries.
const FORCE_KINDS: &str = "drag, gravity";

/// The valid keys of the table that holds `key` (a path like `particles[1].mas`), for messages.
pub(crate) fn valid_keys_for(key: &str) -> String {
    let section = key.split(['[', '.']).next().unwrap_or("");
    let keys = if !key.contains(['[', '.']) {
        TOP_KEYS
    } else {
        match section {
            "particles" => PARTICLE_KEYS,
            "springs" => SPRING_KEYS,
            "forces" => FORCE_KEYS,
            "faces" => FACE_KEYS,
            "generator" => GENERATOR_KEYS,
            _ => TOP_KEYS,
        }
    };
    keys.join(", ")
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    name: Option<String>,
    t_end: Option<f64>,
    dt: Option<f64>,
    gravity: Option<[f64; 3]>,
    known_answer: Option<String>,
    particles: Option<Vec<RawParticle>>,
    springs: Option<Vec<RawSpring>>,
    forces: Option<Vec<RawForce>>,
    faces: Option<Vec<RawFace>>,
    generator: Option<RawGenerator>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParticle {
    position: [f64; 3],
    velocity: Option<[f64; 3]>,
    mass: Option<f64>,
    pinned: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpring {
    particles: [usize; 2],
    k: f64,
    rest_length: Option<f64>,
    damping: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawForce {
    kind: String,
    c: Option<f64>,
    g: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFace {
    particles: Vec<usize>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGenerator {
    kind: String,
    n: usize,
    k: Option<f64>,
    c: Option<f64>,
    t_end: Option<f64>,
    gravity: Option<[f64; 3]>,
}

/// Read and parse a scene file.
///
/// ```
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/cloth-16.toml");
/// let scene = timestep_scenes::load_file(path).unwrap();
/// assert_eq!(scene.name, "cloth-16");
/// ```
pub fn load_file(path: impl AsRef<Path>) -> Result<Scene, SceneError> {
    let path = path.as_ref();
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
        file: file.clone(),
        message: e.to_string(),
    })?;
    from_toml_str(&text, &file)
}

/// A builtin scene by name, else a TOML scene file by path.
///
/// ```
/// assert_eq!(timestep_scenes::load("chain-8").unwrap().particle_count(), 8);
/// assert!(timestep_scenes::load("no-such-scene").is_err());
/// ```
pub fn load(name_or_path: &str) -> Result<Scene, SceneError> {
    match builtin(name_or_path) {
        Err(SceneError::UnknownScene { .. }) => {}
        other => return other,
    }
    let path = Path::new(name_or_path);
    if path.exists() || path.extension().is_some_and(|e| e == "toml") {
        load_file(path)
    } else {
        Err(SceneError::UnknownScene {
            name: name_or_path.to_string(),
            valid: format!("{}, or the path of a .toml scene file", valid_builtins()),
        })
    }
}

/// Parse a scene from TOML text; `file` labels the text in error messages.
///
/// ```
/// let text = r#"
/// t_end = 10.0
/// [[particles]]
/// position = [0.0, 0.0, 0.0]
/// pinned = true
/// [[particles]]
/// position = [1.0, 0.0, 0.0]
/// mass = 1.0
/// [[springs]]
/// particles = [0, 1]
/// k = 1.0
/// rest_length = 0.0
/// "#;
/// let scene = timestep_scenes::from_toml_str(text, "mine.toml").unwrap();
/// assert_eq!(scene.name, "mine");
/// assert_eq!(scene.springs.len(), 1);
/// ```
pub fn from_toml_str(text: &str, file: &str) -> Result<Scene, SceneError> {
    let table: toml::Table = toml::from_str(text).map_err(|e| parse_error(text, file, &e))?;
    check_keys(file, &table)?;
    let raw: RawScene = toml::from_str(text).map_err(|e| parse_error(text, file, &e))?;
    convert(raw, file)
}

/// A TOML error as [`SceneError::Parse`], or [`SceneError::UnknownKey`] for an unknown field.
fn parse_error(text: &str, file: &str, e: &toml::de::Error) -> SceneError {
    let message = e.message().trim().to_string();
    if let Some(rest) = message.strip_prefix("unknown field `") {
        if let Some(end) = rest.find('`') {
            return SceneError::UnknownKey {
                file: file.to_string(),
                key: rest[..end].to_string(),
            };
        }
    }
    let (line, column) = line_column(text, e.span().map_or(0, |s| s.start));
    SceneError::Parse {
        file: file.to_string(),
        line,
        column,
        message,
    }
}

/// 1-based line and column (in characters) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let bytes = &text.as_bytes()[..offset.min(text.len())];
    let line = 1 + bytes.iter().filter(|&&b| b == b'\n').count();
    let line_start = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
    let column = 1 + bytes[line_start..]
        .iter()
        .filter(|&&b| b & 0xC0 != 0x80)
        .count();
    (line, column)
}

/// Report the first key the format does not have, with its path.
fn check_keys(file: &str, table: &toml::Table) -> Result<(), SceneError> {
    check_table(file, "", table, TOP_KEYS)?;
    for (section, keys) in [
        ("particles", PARTICLE_KEYS),
        ("springs", SPRING_KEYS),
        ("forces", FORCE_KEYS),
        ("faces", FACE_KEYS),
    ] {
        if let Some(toml::Value::Array(items)) = table.get(section) {
            for (i, item) in items.iter().enumerate() {
                if let toml::Value::Table(t) = item {
                    check_table(file, &format!("{section}[{i}]."), t, keys)?;
                }
            }
        }
    }
    if let Some(toml::Value::Table(t)) = table.get("generator") {
        check_table(file, "generator.", t, GENERATOR_KEYS)?;
    }
    Ok(())
}

fn check_table(
    file: &str,
    prefix: &str,
    table: &toml::Table,
    keys: &[&str],
) -> Result<(), SceneError> {
    match table.keys().find(|k| !keys.contains(&k.as_str())) {
        Some(k) => Err(SceneError::UnknownKey {
            file: file.to_string(),
            key: format!("{prefix}{k}"),
        }),
        None => Ok(()),
    }
}

/// Builds [`SceneError::InvalidValue`] for one file.
struct Checker<'a> {
    file: &'a str,
}

impl Checker<'_> {
    fn invalid(&self, field: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::InvalidValue {
            file: self.file.to_string(),
            field: field.into(),
            message: message.into(),
        }
    }

    /// A finite number > 0 (`unit` for the message).
    fn positive(&self, field: &str, v: f64, unit: &str) -> Result<f64, SceneError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(
                field,
                format!("must be a finite number > 0 {unit}, got {v}"),
            ))
        }
    }

    /// A finite number >= 0.
    fn non_negative(&self, field: &str, v: f64, unit: &str) -> Result<f64, SceneError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(
                field,
                format!("must be a finite number >= 0 {unit}, got {v}"),
            ))
        }
    }

    /// Three finite numbers.
    fn finite3(&self, field: &str, v: [f64; 3], unit: &str) -> Result<[f64; 3], SceneError> {
        match v.iter().position(|a| !a.is_finite()) {
            None => Ok(v),
            Some(k) => Err(self.invalid(
                field,
                format!(
                    "component {k} must be a finite number of {unit}, got {} in [{}, {}, {}]",
                    v[k], v[0], v[1], v[2]
                ),
            )),
        }
    }

    /// A key that the generator form does not use.
    fn not_with_generator(&self, field: &str, given: bool, hint: &str) -> Result<(), SceneError> {
        if given {
            Err(self.invalid(field, format!("is not used with [generator]: {hint}")))
        } else {
            Ok(())
        }
    }
}

/// The scene name: the file's `name`, else the file stem of its label.
fn scene_name(name: Option<String>, file: &str) -> String {
    name.unwrap_or_else(|| {
        Path::new(file)
            .file_stem()
            .map_or_else(|| file.to_string(), |s| s.to_string_lossy().into_owned())
    })
}

fn convert(raw: RawScene, file: &str) -> Result<Scene, SceneError> {
    let ck = Checker { file };
    let dt = raw.dt.map(|dt| ck.positive("dt", dt, "s")).transpose()?;
    match (raw.particles.is_some(), raw.generator.is_some()) {
        (true, true) => Err(ck.invalid(
            "generator",
            "a scene gives either [[particles]] or [generator], not both",
        )),
        (false, false) => Err(ck.invalid(
            "particles",
            "missing: a scene gives either [[particles]] (with [[springs]] and [[forces]]) or a [generator]",
        )),
        (false, true) => convert_generator(raw, dt, &ck),
        (true, false) => convert_explicit(raw, dt, &ck),
    }
    .and_then(|scene| check_dt_advances(scene, &ck))
}

/// A file's `dt` must advance time at its `t_end` (`t_end + dt != t_end` in f64): else
/// time would stand still before the end and the run could never finish.
fn check_dt_advances(scene: Scene, ck: &Checker) -> Result<Scene, SceneError> {
    match scene.dt {
        Some(dt) if scene.t_end + dt == scene.t_end => Err(ck.invalid(
            "dt",
            format!(
                "{dt:e} s is too small to advance time at t_end = {:e} s (t_end + dt == t_end)",
                scene.t_end
            ),
        )),
        _ => Ok(scene),
    }
}

fn convert_generator(raw: RawScene, dt: Option<f64>, ck: &Checker) -> Result<Scene, SceneError> {
    ck.not_with_generator("t_end", raw.t_end.is_some(), "set generator.t_end")?;
    ck.not_with_generator("gravity", raw.gravity.is_some(), "set generator.gravity")?;
    ck.not_with_generator(
        "springs",
        raw.springs.is_some(),
        "the generator makes the springs",
    )?;
    ck.not_with_generator(
        "forces",
        raw.forces.is_some(),
        "the generator makes the forces; set generator.c or generator.gravity",
    )?;
    ck.not_with_generator(
        "faces",
        raw.faces.is_some(),
        "the generator makes the faces (cloth: one quad per cell)",
    )?;
    ck.not_with_generator(
        "known_answer",
        raw.known_answer.is_some(),
        "the chain and cloth scenes have no known answer",
    )?;
    let g = raw.generator.expect("generator form");
    let gen = Generator::from_kind(&g.kind).ok_or_else(|| {
        ck.invalid(
            "generator.kind",
            format!(
                "unknown generator `{}`: valid kinds are chain, cloth",
                g.kind
            ),
        )
    })?;
    let overrides = GeneratorOverrides {
        k: g.k,
        c: g.c,
        t_end: g.t_end,
        gravity: g.gravity,
    };
    let mut scene = generate(gen, g.n, &overrides, ck.file, "generator.").map_err(|e| match e {
        SceneError::TooSmall { .. } | SceneError::TooLarge { .. } => {
            ck.invalid("generator.n", e.to_string())
        }
        e => e,
    })?;
    scene.name = scene_name(raw.name, ck.file);
    scene.dt = dt;
    Ok(scene)
}

/// A file that claims a known answer must be that builtin scene (t_end and dt may differ).
fn check_known_answer(scene: &Scene, answer: KnownAnswer, ck: &Checker) -> Result<(), SceneError> {
    let reference = builtin(answer.scene_name())?;
    let differs = if scene.system.particles() != reference.system.particles() {
        Some("particles (masses or pins)")
    } else if scene.initial != reference.initial {
        Some("initial state")
    } else if scene.springs != reference.springs {
        Some("springs")
    } else if scene.forces != reference.forces {
        Some("forces")
    } else {
        None
    };
    match differs {
        None => Ok(()),
        Some(what) => Err(ck.invalid(
            "known_answer",
            format!(
                "the answer `{}` holds only for the builtin scene of that name, and this scene's {what} differ",
                answer.scene_name()
            ),
        )),
    }
}
