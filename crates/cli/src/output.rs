//! Trajectory files (CSV or JSON lines), written to a temporary name and renamed when complete.
use anyhow::{bail, Context, Result};
use serde::Serialize;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use timestep_model::State;

/// The format of a trajectory file, chosen by its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `.csv`: one row per written step.
    Csv,
    /// `.jsonl` or `.json`: one JSON object per line.
    JsonLines,
}

/// Writes every K-th state of a run to a file; `finish` renames it into place.
pub struct TrajectoryWriter {
    format: Format,
    final_path: PathBuf,
    temp_path: PathBuf,
    out: Option<BufWriter<File>>,
    error: Option<std::io::Error>,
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
            Some("jsonl") | Some("json") => Format::JsonLines,
            other => bail!(
                "--out {}: unknown extension {:?}; valid: .csv, .jsonl, .json, .obj (or --format)",
                path.display(),
                other.unwrap_or("")
            ),
        };
        Self::create_as(path, particles, format)
    }

    /// Open `<path>.tmp` beside `path` for `format`, whatever the extension.
    pub fn create_as(path: &Path, particles: usize, format: Format) -> Result<Self> {
        let mut temp = path.as_os_str().to_owned();
        temp.push(".tmp");
        let temp_path = PathBuf::from(temp);
        let file = File::create(&temp_path).with_context(|| {
            format!(
                "--out {}: cannot write {}",
                path.display(),
                temp_path.display()
            )
        })?;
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
        Ok(Self {
            format,
            final_path: path.to_path_buf(),
            temp_path,
            out: Some(out),
            error: None,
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
                let mut line = format!("{step},{t},{energy}");
                for a in state.x.iter().chain(&state.v) {
                    line.push(',');
                    line.push_str(&a.to_string());
                }
                writeln!(out, "{line}")
            }
            Format::JsonLines => {
                let line = Line {
                    step,
                    t,
                    energy,
                    x: &state.x,
                    v: &state.v,
                };
                serde_json::to_writer(&mut *out, &line)
                    .map_err(std::io::Error::other)
                    .and_then(|()| writeln!(out))
            }
        };
        if let Err(e) = result {
            self.error = Some(e);
        }
    }

    /// Flush and rename the temporary file to the final name.
    pub fn finish(mut self) -> Result<()> {
        let out = self.out.take().expect("finish called once");
        if let Some(e) = self.error.take() {
            let _ = std::fs::remove_file(&self.temp_path);
            return Err(e).with_context(|| format!("writing {}", self.temp_path.display()));
        }
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all().ok();
        std::fs::rename(&self.temp_path, &self.final_path).with_context(|| {
            format!(
                "renaming {} to {}",
                self.temp_path.display(),
                self.final_path.display()
            )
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

/// The `--format` choices of `timestep run --out`.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutFormat {
    /// One CSV file.
    Csv,
    /// One JSON-lines file.
    Jsonl,
    /// A sequence of Wavefront OBJ files, one per written step, springs as line elements.
    Obj,
}

impl OutFormat {
    /// The format `--out PATH` asks for: `format` if given, else the extension of `path`.
    pub fn resolve(path: &Path, format: Option<OutFormat>) -> Option<OutFormat> {
        format.or_else(|| match path.extension().and_then(|e| e.to_str()) {
            Some("obj") => Some(OutFormat::Obj),
            Some("csv") => Some(OutFormat::Csv),
            Some("jsonl") | Some("json") => Some(OutFormat::Jsonl),
            _ => None,
        })
    }
}

/// Writes each state as its own OBJ file: `v` lines for the particles (m), `l` lines (1-based)
/// for the springs. Frame names come from the pattern of `--out`: a run of `#` in the name is
/// replaced by the zero-padded frame number (`frame_####.obj`), else `_0001` goes before
/// `.obj`; a path without the `.obj` extension is a directory of `frame_0001.obj`, ...
/// Frame 1 is the initial state. Each file is written under a temporary name, then renamed.
pub struct ObjSequence {
    dir: PathBuf,
    prefix: String,
    suffix: String,
    width: usize,
    object: String,
    springs: Vec<(usize, usize)>,
    frames: usize,
    text: String,
    error: Option<anyhow::Error>,
}

impl ObjSequence {
    /// Check the pattern (creating its directory if needed) and that it is writable.
    pub fn create(path: &Path, object: &str, springs: Vec<(usize, usize)>) -> Result<Self> {
        let is_obj = path.extension().and_then(|e| e.to_str()) == Some("obj");
        let (dir, name) = if is_obj {
            let dir = match path.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => PathBuf::from("."),
            };
            let name = path
                .file_name()
                .and_then(|n| n.to_str())
                .with_context(|| format!("--out {}: not a UTF-8 file name", path.display()))?;
            (dir, name.to_string())
        } else {
            (path.to_path_buf(), "frame_####.obj".to_string())
        };
        let stem = &name[..name.len() - ".obj".len()];
        let (prefix, suffix, width) = match stem.find('#') {
            Some(start) => {
                let width = stem[start..].chars().take_while(|&c| c == '#').count();
                (
                    stem[..start].to_string(),
                    format!("{}.obj", &stem[start + width..]),
                    width,
                )
            }
            None => (format!("{stem}_"), ".obj".to_string(), 4),
        };
        std::fs::create_dir_all(&dir).with_context(|| {
            format!("--out {}: cannot create {}", path.display(), dir.display())
        })?;
        let probe = dir.join(format!(".{prefix}probe.tmp"));
        File::create(&probe).with_context(|| {
            format!(
                "--out {}: cannot write in {}",
                path.display(),
                dir.display()
            )
        })?;
        let _ = std::fs::remove_file(&probe);
        Ok(Self {
            dir,
            prefix,
            suffix,
            width,
            object: object.to_string(),
            springs,
            frames: 0,
            text: String::new(),
            error: None,
        })
    }

    /// Path of frame `n` (1-based).
    pub fn frame_path(&self, n: usize) -> PathBuf {
        let name = format!(
            "{}{:0width$}{}",
            self.prefix,
            n,
            self.suffix,
            width = self.width
        );
        self.dir.join(name)
    }

    /// Write the next frame, the state at time `time` (s); the first error is kept and
    /// reported by `finish`.
    pub fn write(&mut self, step: usize, time: f64, state: &State, energy: f64) {
        use std::fmt::Write as _;
        if self.error.is_some() {
            return;
        }
        self.frames += 1;
        let t = &mut self.text;
        t.clear();
        let _ = writeln!(
            t,
            "# timestep: {} step {step} t = {time} s energy = {energy} J",
            self.object
        );
        let _ = writeln!(t, "o {}", self.object);
        for p in state.x.chunks_exact(3) {
            let _ = writeln!(t, "v {} {} {}", p[0], p[1], p[2]);
        }
        for &(i, j) in &self.springs {
            let _ = writeln!(t, "l {} {}", i + 1, j + 1);
        }
        let path = self.frame_path(self.frames);
        let mut temp = path.as_os_str().to_owned();
        temp.push(".tmp");
        let temp = PathBuf::from(temp);
        let result = std::fs::write(&temp, self.text.as_bytes())
            .and_then(|()| std::fs::rename(&temp, &path))
            .with_context(|| format!("writing {}", path.display()));
        if let Err(e) = result {
            let _ = std::fs::remove_file(&temp);
            self.error = Some(e);
        }
    }

    /// Report the first error, if any.
    pub fn finish(self) -> Result<()> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// Where `timestep run --out` sends the states it writes.
pub enum FrameWriter {
    /// One CSV or JSON-lines file.
    Trajectory(TrajectoryWriter),
    /// One OBJ file per written state.
    Obj(ObjSequence),
}

impl FrameWriter {
    /// Append one state, at time `t` (s).
    pub fn write(&mut self, step: usize, t: f64, state: &State, energy: f64) {
        match self {
            FrameWriter::Trajectory(w) => w.write(step, t, state, energy),
            FrameWriter::Obj(w) => w.write(step, t, state, energy),
        }
    }

    /// Finish writing (rename into place, report the first error).
    pub fn finish(self) -> Result<()> {
        match self {
            FrameWriter::Trajectory(w) => w.finish(),
            FrameWriter::Obj(w) => w.finish(),
        }
    }
}
