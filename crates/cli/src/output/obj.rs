//! An OBJ sequence: one Wavefront OBJ file per written state.
use super::frames::FramePattern;
use super::{Mesh, Written};
use anyhow::{Context, Result};
use std::fs::File;
use std::path::PathBuf;
use timestep_charts::number_format::readable;
use timestep_model::State;

/// Writes each state as its own OBJ file ([`Mesh::write_obj`]), named by the `--out`
/// pattern ([`FramePattern`]); frame 1 is the initial state. Frames of the same pattern left
/// by an earlier run are removed before the first step. Each file is written under a temporary
/// name, then renamed. A sequence dropped unfinished, or finished with an error, removes the
/// frames it wrote (and the directory it made, when empty): a failed run leaves no part of
/// a sequence.
pub struct ObjSequence {
    pattern: FramePattern,
    /// The directory did not exist and `create` made it.
    made_dir: bool,
    /// `finish` succeeded: the frames stay.
    kept: bool,
    mesh: Mesh,
    frames: usize,
    text: String,
    written: Written,
    error: Option<anyhow::Error>,
}

impl ObjSequence {
    /// Check the pattern (creating its directory if needed) and that it is writable, then
    /// remove the frames of an earlier run of the same pattern.
    pub fn create(path: &std::path::Path, mesh: Mesh) -> Result<Self> {
        let pattern = FramePattern::parse(path)?;
        let dir = &pattern.dir;
        let made_dir = !dir.exists();
        std::fs::create_dir_all(dir).with_context(|| {
            format!("--out {}: cannot create {}", path.display(), dir.display())
        })?;
        let probe = dir.join(".timestep-probe.tmp");
        File::create(&probe).with_context(|| {
            format!(
                "--out {}: cannot write in {}",
                path.display(),
                dir.display()
            )
        })?;
        let _ = std::fs::remove_file(&probe);
        let removed = pattern.remove_earlier_frames()?;
        Ok(Self {
            pattern,
            made_dir,
            kept: false,
            mesh,
            frames: 0,
            text: String::new(),
            written: Written {
                files: Vec::new(),
                removed,
            },
            error: None,
        })
    }

    /// Path of frame `n` (1-based).
    pub fn frame_path(&self, n: usize) -> PathBuf {
        self.pattern.path(n)
    }

    /// Write the next frame, the state at time `t` (s); the first error is kept and reported
    /// by `finish`.
    pub fn write(&mut self, step: usize, t: f64, state: &State, energy: f64) {
        if self.error.is_some() {
            return;
        }
        self.frames += 1;
        let comment = frame_comment(step, t, energy);
        self.mesh.write_obj(&mut self.text, &comment, &state.x);
        let path = self.frame_path(self.frames);
        match write_renamed(&path, self.text.as_bytes()) {
            Ok(()) => self.written.files.push(path),
            Err(e) => self.error = Some(e),
        }
    }

    /// Report the first error, if any (the frames written are removed), else what was
    /// written.
    pub fn finish(mut self) -> Result<Written> {
        match self.error.take() {
            Some(e) => Err(e),
            None => {
                self.kept = true;
                Ok(std::mem::take(&mut self.written))
            }
        }
    }
}

impl Drop for ObjSequence {
    fn drop(&mut self) {
        if self.kept {
            return;
        }
        for path in &self.written.files {
            let _ = std::fs::remove_file(path);
        }
        if self.made_dir {
            // Only when empty: `remove_dir` refuses a directory with files in it.
            let _ = std::fs::remove_dir(&self.pattern.dir);
        }
    }
}

/// The comment line of a frame's OBJ file: its step, time and energy as a person reads them
/// ([`readable`]).
pub(super) fn frame_comment(step: usize, t: f64, energy: f64) -> String {
    format!(
        "step {step} t = {} s energy = {} J",
        readable(t),
        readable(energy)
    )
}

/// Write `bytes` to `<path>.tmp`, then rename it to `path`.
pub(super) fn write_renamed(path: &std::path::Path, bytes: &[u8]) -> Result<()> {
    let mut temp = path.as_os_str().to_owned();
    temp.push(".tmp");
    let temp = PathBuf::from(temp);
    let result = std::fs::write(&temp, bytes)
        .and_then(|()| std::fs::rename(&temp, path))
        .with_context(|| format!("writing {}", path.display()));
    if result.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    result
}
