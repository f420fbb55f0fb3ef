//! The names of an OBJ sequence's frames, from the pattern of `--out`, and the frames of an
//! earlier run of the same pattern.
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// Frame `n` is `dir/{prefix}{n:0width}{suffix}`.
pub struct FramePattern {
    /// The directory of the frames.
    pub dir: PathBuf,
    prefix: String,
    suffix: String,
    width: usize,
}

impl FramePattern {
    /// The pattern of `--out PATH`: a run of `#` in the name is the zero-padded frame number
    /// (`frame_####.obj`), else `_0001` goes before `.obj`; a path without the `.obj`
    /// extension is a directory of `frame_0001.obj`, ...
    pub fn parse(path: &Path) -> Result<Self> {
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
        Ok(Self {
            dir,
            prefix,
            suffix,
            width,
        })
    }

    /// Path of frame `n` (1-based).
    pub fn path(&self, n: usize) -> PathBuf {
        let name = format!(
            "{}{:0width$}{}",
            self.prefix,
            n,
            self.suffix,
            width = self.width
        );
        self.dir.join(name)
    }

    /// A file name this pattern gives some frame number (or its temporary file).
    fn is_frame_name(&self, name: &str) -> bool {
        let name = name.strip_suffix(".tmp").unwrap_or(name);
        let Some(number) = name
            .strip_prefix(&self.prefix)
            .and_then(|rest| rest.strip_suffix(&self.suffix))
        else {
            return false;
        };
        number.len() >= self.width && number.bytes().all(|b| b.is_ascii_digit())
    }

    /// Remove the files of the directory that are frames of this pattern (an earlier run's),
    /// so no old frame stays among the new ones; the removed paths, sorted. Files of other
    /// names are left alone.
    pub fn remove_earlier_frames(&self) -> Result<Vec<PathBuf>> {
        let entries = std::fs::read_dir(&self.dir)
            .with_context(|| format!("--out: cannot list {}", self.dir.display()))?;
        let mut removed = Vec::new();
        for entry in entries {
            let entry = entry.with_context(|| format!("--out: listing {}", self.dir.display()))?;
            let is_file = entry.file_type().is_ok_and(|t| t.is_file());
            let name = entry.file_name();
            if is_file && name.to_str().is_some_and(|n| self.is_frame_name(n)) {
                let path = entry.path();
                std::fs::remove_file(&path).with_context(|| {
                    format!("--out: cannot remove {} of an earlier run", path.display())
                })?;
                removed.push(path);
            }
        }
        removed.sort();
        Ok(removed)
    }
}
