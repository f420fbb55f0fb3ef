//! Trajectory files (CSV, JSON lines or JSON), written to a temporary name and renamed when
//! complete.
use super::Written;
use anyhow::{bail, Context, Result};
use serde::Serialize;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use timestep_charts::number_format::shortest_f64;
use timestep_model::State;

/// The format of a trajectory file, chosen by its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `.csv`: one row per written step.
    Csv,
    /// `.jsonl`: one JSON object per line.
    JsonLines,
    /// `.json`: one JSON array of the objects `.jsonl` writes one per line.
    Json,
}

/// Writes every K-th state of a run to a file; `finish` renames it into place.
pub struct TrajectoryWriter {
    format: Format,
    final_path: PathBuf,
    temp_path: PathBuf,
    out: Option<BufWriter<File>>,
    error: Option<std::io::Error>,
    /// States written so far (the JSON array's separators).
    lines: usize,
}

#[derive(Serialize)]
struct Line<'a> {
    step: usize,
    t: f64,
    energy: f64,
    x: &'a [f64],
    v: &'a [f64],
}

impl TrajectoryWriter {
    /// Open `<path>.tmp` beside `path` (fails early on an unwritable path or unknown extension).
    pub fn create(path: &Path, particles: usize) -> Result<Self> {
        let format = match path.extension().and_then(|e| e.to_str()) {
            Some("csv") => Format::Csv,
            Some("jsonl") => Format::JsonLines,
            Some("json") => Format::Json,
            other => bail!(
                "--out {}: unknown extension {:?}; valid: .csv, .jsonl, .json, .obj, .pc2 (or --format)",
                path.display(),
                other.unwrap_or("")
            ),
        };
        Self::create_as(path, particles, format)
    }

    /// Open `<path>.tmp` beside `path` for `format`, whatever the extension.
    pub fn create_as(path: &Path, particles: usize, format: Format) -> Result<Self> {
        let (temp_path, file) = super::create_temp(path)?;
        let mut out = BufWriter::new(file);
        if format == Format::Csv {
            let mut header = String::from("step,t,energy");
            for axis in ["x", "v"] {
                for i in 0..particles {
                    for c in ["x", "y", "z"] {
                        header.push_str(&format!(",{axis}{i}_{c}"));
                    }
                }
            }
            writeln!(out, "{header}")?;
        }
        if format == Format::Json {
            write!(out, "[")?;
        }
        Ok(Self {
            format,
            final_path: path.to_path_buf(),
            temp_path,
            out: Some(out),
            error: None,
            lines: 0,
        })
    }

    /// Append one state at time `t` (s); the first I/O error is kept and reported by `finish`.
    pub fn write(&mut self, step: usize, t: f64, state: &State, energy: f64) {
        if self.error.is_some() {
            return;
        }
        let Some(out) = self.out.as_mut() else { return };
        let result = match self.format {
            Format::Csv => {
                let mut line = format!("{step},{},{}", shortest_f64(t), shortest_f64(energy));
                for &a in state.x.iter().chain(&state.v) {
                    line.push(',');
                    line.push_str(&shortest_f64(a));
                }
                writeln!(out, "{line}")
            }
            Format::JsonLines | Format::Json => {
                let separator = match (self.format, self.lines) {
                    (Format::Json, 0) => "\n",
                    (Format::Json, _) => ",\n",
                    _ => "",
                };
                let line = Line {
                    step,
                    t,
                    energy,
                    x: &state.x,
                    v: &state.v,
                };
                out.write_all(separator.as_bytes())
                    .and_then(|()| {
                        serde_json::to_writer(&mut *out, &line).map_err(std::io::Error::other)
                    })
                    .and_then(|()| match self.format {
                        Format::Json => Ok(()),
                        _ => writeln!(out),
                    })
            }
        };
        match result {
            Ok(()) => self.lines += 1,
            Err(e) => self.error = Some(e),
        }
    }

    /// Close the JSON array, flush and rename the temporary file to the final name.
    pub fn finish(mut self) -> Result<Written> {
        let mut out = self.out.take().expect("finish called once");
        if self.format == Format::Json && self.error.is_none() {
            self.error = write!(out, "\n]\n").err();
        }
        if let Some(e) = self.error.take() {
            let _ = std::fs::remove_file(&self.temp_path);
            return Err(e).with_context(|| format!("writing {}", self.temp_path.display()));
        }
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all().ok();
        if let Err(e) = std::fs::rename(&self.temp_path, &self.final_path) {
            let _ = std::fs::remove_file(&self.temp_path);
            return Err(e).with_context(|| {
                format!(
                    "renaming {} to {}",
                    self.temp_path.display(),
                    self.final_path.display()
                )
            });
        }
        Ok(Written {
            files: vec![self.final_path.clone()],
            removed: Vec::new(),
        })
    }
}

impl Drop for TrajectoryWriter {
    fn drop(&mut self) {
        if self.out.is_some() {
            let _ = std::fs::remove_file(&self.temp_path);
        }
    }
}
