//! What `timestep run --out` writes: a trajectory file (CSV, JSON lines, JSON), an OBJ
//! sequence, or a PC2 point cache beside one OBJ; and the report of what was written where.
mod frames;
mod mesh;
mod obj;
mod pc2;
mod trajectory;

use anyhow::{Context, Result};
use serde::Serialize;
use std::path::{Path, PathBuf};
use timestep_model::State;

pub use mesh::Mesh;
pub use obj::ObjSequence;
pub use pc2::PointCache;
pub use trajectory::{Format, TrajectoryWriter};

/// Refuse, before any work, a file path `--out` cannot end up at: an existing directory (the
/// rename at the end would fail), a missing parent directory.
fn check_file_path(path: &Path) -> Result<()> {
    if path.is_dir() {
        anyhow::bail!(
            "--out {}: is a directory; name a file in it (e.g. {})",
            path.display(),
            path.join("out.csv").display()
        );
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        anyhow::bail!(
            "--out {}: the directory {} does not exist",
            path.display(),
            parent.display()
        );
    }
    Ok(())
}

/// Create `<path>.tmp`, where a writer writes until its run ends and renames it to `path`
/// (so a failed run never leaves a half-written file under the name asked for); `path` is
/// checked first ([`check_file_path`]).
fn create_temp(path: &Path) -> Result<(PathBuf, std::fs::File)> {
    check_file_path(path)?;
    let mut temp = path.as_os_str().to_owned();
    temp.push(".tmp");
    let temp_path = PathBuf::from(temp);
    let file = std::fs::File::create(&temp_path).with_context(|| {
        format!(
            "--out {}: cannot write {}",
            path.display(),
            temp_path.display()
        )
    })?;
    Ok((temp_path, file))
}

/// The `--format` choices of `timestep run --out`.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutFormat {
    /// One CSV file.
    Csv,
    /// One JSON-lines file: one JSON object per written state.
    Jsonl,
    /// One JSON file: an array of the objects `jsonl` writes one per line.
    Json,
    /// A sequence of Wavefront OBJ files, one per written state.
    Obj,
    /// One PC2 point cache (Blender's Mesh Cache modifier) beside one OBJ of the first frame.
    Pc2,
}

impl OutFormat {
    /// The format `--out PATH` asks for: `format` if given, else the extension of `path`.
    pub fn resolve(path: &Path, format: Option<OutFormat>) -> Option<OutFormat> {
        format.or_else(|| match path.extension().and_then(|e| e.to_str()) {
            Some("obj") => Some(OutFormat::Obj),
            Some("csv") => Some(OutFormat::Csv),
            Some("jsonl") => Some(OutFormat::Jsonl),
            Some("json") => Some(OutFormat::Json),
            Some("pc2") => Some(OutFormat::Pc2),
            _ => None,
        })
    }
}

/// What `--out` wrote, and the frames of an earlier run it removed (`run --json`: `out`).
#[derive(Serialize, Debug, Default)]
pub struct Written {
    /// Every file written, in order.
    pub files: Vec<PathBuf>,
    /// Frames of an earlier run of the same `--out` pattern, removed before the first step.
    pub removed: Vec<PathBuf>,
}

impl std::fmt::Display for Written {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.files.len() {
            0..=2 => write!(f, "wrote {}", file_list(&self.files))?,
            n => write!(f, "wrote {n} files: {}", file_list(&self.files))?,
        }
        match self.removed.len() {
            0 => {}
            1 => write!(
                f,
                "; removed 1 frame of an earlier run first: {}",
                file_list(&self.removed)
            )?,
            n => write!(
                f,
                "; removed {n} frames of an earlier run first: {}",
                file_list(&self.removed)
            )?,
        }
        Ok(())
    }
}

/// `nothing`, `a`, `a and b`, or `first ... last`.
fn file_list(files: &[PathBuf]) -> String {
    match files {
        [] => "nothing".to_string(),
        [a] => a.display().to_string(),
        [a, b] => format!("{} and {}", a.display(), b.display()),
        [a, .., z] => format!("{} ... {}", a.display(), z.display()),
    }
}

/// Where `timestep run --out` sends the states it writes.
pub enum FrameWriter {
    /// One CSV, JSON-lines or JSON file.
    Trajectory(TrajectoryWriter),
    /// One OBJ file per written state.
    Obj(ObjSequence),
    /// One PC2 point cache and one OBJ of the first frame.
    Pc2(PointCache),
}

impl FrameWriter {
    /// Append one state, at time `t` (s).
    pub fn write(&mut self, step: usize, t: f64, state: &State, energy: f64) {
        match self {
            FrameWriter::Trajectory(w) => w.write(step, t, state, energy),
            FrameWriter::Obj(w) => w.write(step, t, state, energy),
            FrameWriter::Pc2(w) => w.write(step, t, state, energy),
        }
    }

    /// Finish writing (rename into place, report the first error); what was written where.
    pub fn finish(self) -> Result<Written> {
        match self {
            FrameWriter::Trajectory(w) => w.finish(),
            FrameWriter::Obj(w) => w.finish(),
            FrameWriter::Pc2(w) => w.finish(),
        }
    }
}
