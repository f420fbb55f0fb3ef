//! A PC2 point cache, the format of Blender's Mesh Cache modifier (and 3ds Max's Point
//! Cache): a 32-byte header, then every frame's positions as little-endian float32.
//!
//! Header: `char[12]` "POINTCACHE2\0", `int32` version = 1, `int32` points, `float32` start
//! frame, `float32` sample rate (frames per sample), `int32` samples; then samples x points x
//! (x, y, z) `float32`. timestep writes start frame 1 (frame 1 is the initial state, as in an
//! OBJ sequence) and sample rate 1 (one written state per frame).
use super::obj::write_renamed;
use super::{Mesh, Written};
use anyhow::{bail, Context, Result};
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use timestep_model::State;

/// The PC2 signature: "POINTCACHE2" and a NUL.
pub const SIGNATURE: &[u8; 12] = b"POINTCACHE2\0";
/// Byte offset of the header's sample count, patched when the run is over.
const SAMPLES_OFFSET: u64 = 28;

/// Writes every written state into one `.pc2` file, and the first one as an OBJ beside it
/// (same stem, `.obj`) with the scene's faces: import the OBJ, then point a Mesh Cache
/// modifier at the `.pc2`. The cache is written under a temporary name and renamed by `finish`,
/// which also writes the OBJ (held in memory until then): a run that fails leaves neither.
pub struct PointCache {
    path: PathBuf,
    temp_path: PathBuf,
    obj_path: PathBuf,
    mesh: Mesh,
    points: usize,
    samples: u32,
    /// The OBJ of the first frame, written beside the cache by `finish`.
    first_obj: String,
    bytes: Vec<u8>,
    out: Option<BufWriter<File>>,
    error: Option<anyhow::Error>,
}

impl PointCache {
    /// Open `<path>.tmp` and write the header (0 samples until `finish`); fails early on an
    /// unwritable path, or a `.obj` path (the OBJ of the first frame goes there).
    pub fn create(path: &Path, mesh: Mesh, points: usize) -> Result<Self> {
        let obj_path = path.with_extension("obj");
        if obj_path == path {
            bail!(
                "--out {}: a PC2 cache cannot be named .obj (the OBJ of the first frame goes beside it): name it .pc2",
                path.display()
            );
        }
        if obj_path.is_dir() {
            bail!(
                "--out {}: the OBJ of the first frame goes to {}, which is a directory",
                path.display(),
                obj_path.display()
            );
        }
        let (temp_path, file) = super::create_temp(path)?;
        let count = i32::try_from(points).with_context(|| {
            format!(
                "--out {}: {points} points overflow PC2's int32",
                path.display()
            )
        })?;
        let mut out = BufWriter::new(file);
        out.write_all(SIGNATURE)?;
        out.write_all(&1i32.to_le_bytes())?;
        out.write_all(&count.to_le_bytes())?;
        out.write_all(&1f32.to_le_bytes())?;
        out.write_all(&1f32.to_le_bytes())?;
        out.write_all(&0i32.to_le_bytes())?;
        Ok(Self {
            path: path.to_path_buf(),
            temp_path,
            obj_path,
            mesh,
            points,
            samples: 0,
            first_obj: String::new(),
            bytes: Vec::with_capacity(12 * points),
            out: Some(out),
            error: None,
        })
    }

    /// Append one state's positions as float32 (and write the OBJ from the first); the
    /// first error is kept and reported by `finish`.
    pub fn write(&mut self, step: usize, t: f64, state: &State, energy: f64) {
        if self.error.is_some() {
            return;
        }
        if self.samples == 0 {
            let comment = format!(
                "{}; positions of every frame in {}",
                super::obj::frame_comment(step, t, energy),
                self.path.display()
            );
            self.mesh.write_obj(&mut self.first_obj, &comment, &state.x);
        }
        debug_assert_eq!(state.x.len(), 3 * self.points);
        self.bytes.clear();
        for &a in &state.x {
            self.bytes.extend_from_slice(&(a as f32).to_le_bytes());
        }
        let Some(out) = self.out.as_mut() else { return };
        match out.write_all(&self.bytes) {
            Ok(()) => self.samples += 1,
            Err(e) => {
                self.error = Some(
                    anyhow::Error::new(e).context(format!("writing {}", self.temp_path.display())),
                )
            }
        }
    }

    /// Patch the sample count into the header, flush and rename the cache into place, then
    /// write the OBJ of the first frame; on any error the temporary file is removed (and
    /// dropping an unfinished cache removes it too).
    pub fn finish(mut self) -> Result<Written> {
        let result = self.complete();
        if result.is_err() {
            let _ = std::fs::remove_file(&self.temp_path);
        }
        self.out = None;
        result
    }

    /// The steps of [`PointCache::finish`].
    fn complete(&mut self) -> Result<Written> {
        let out = self.out.take().expect("finish called once");
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let temp = self.temp_path.display().to_string();
        let mut file = out.into_inner().map_err(|e| e.into_error())?;
        let samples = i32::try_from(self.samples).context("PC2 sample count overflows int32")?;
        file.seek(SeekFrom::Start(SAMPLES_OFFSET))
            .and_then(|_| file.write_all(&samples.to_le_bytes()))
            .with_context(|| format!("writing {temp}"))?;
        file.sync_all().ok();
        std::fs::rename(&self.temp_path, &self.path)
            .with_context(|| format!("renaming {temp} to {}", self.path.display()))?;
        if self.samples > 0 {
            if let Err(e) = write_renamed(&self.obj_path, self.first_obj.as_bytes()) {
                // A cache without its OBJ is no export: take it back.
                let _ = std::fs::remove_file(&self.path);
                return Err(e);
            }
        }
        let mut files = vec![self.path.clone()];
        if self.samples > 0 {
            files.push(self.obj_path.clone());
        }
        Ok(Written {
            files,
            removed: Vec::new(),
        })
    }
}

impl Drop for PointCache {
    fn drop(&mut self) {
        if self.out.is_some() {
            let _ = std::fs::remove_file(&self.temp_path);
        }
    }
}
