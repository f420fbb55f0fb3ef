//! What the advice keeps on disk between runs (`AdviceOptions::cache_dir`): the calibrated
//! step cost of each candidate (per machine and binary), each measured stable dt (per binary)
//! and the references (by scene content, `timestep_precision::Reference::obtain`). Reruns then
//! read the same numbers: the ranking is arithmetic on them, not a fresh timing.
use crate::{AdviceOptions, CostSampling};
use std::collections::HashMap;
use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};
use timestep_precision::{content_hash, scene_hash};
use timestep_scenes::Scene;
use timestep_stability::Limit;

/// A calibrated step cost: what one candidate's steps cost on this machine and binary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Least wall time per step (s) over the timed batches: the ranking's unit cost.
    pub seconds: f64,
    /// Spread of the batches' time per step over their median (information only).
    pub noise: f64,
    /// Newton iterations per step in the timed batches (0 for a method without Newton).
    pub newton_per_step: f64,
}

/// The advice's cache in one directory, with the keys of this machine and binary.
#[derive(Debug, Clone)]
pub(crate) struct AdviceCache {
    dir: PathBuf,
    /// The binary (path, size, modification time) and the crate version.
    binary: String,
    /// The binary and the machine (host name, CPU model, logical CPUs).
    machine: String,
    recalibrate: bool,
}

/// The hash of the running binary: its path, size and modification time, and this crate's
/// version (a rebuilt binary gets new costs and limits).
fn binary_key() -> String {
    let exe = std::env::current_exe().ok();
    let meta = exe.as_ref().and_then(|p| std::fs::metadata(p).ok());
    let modified = meta
        .as_ref()
        .and_then(|m| m.modified().ok())
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_nanos());
    let text = format!(
        "{:?} {} {modified} {}",
        exe,
        meta.map_or(0, |m| m.len()),
        env!("CARGO_PKG_VERSION")
    );
    content_hash(text.as_bytes())
}

/// The hash of the machine: host name, CPU model and logical CPUs.
fn machine_key() -> String {
    let read = |p: &str| std::fs::read_to_string(p).unwrap_or_default();
    let cpuinfo = read("/proc/cpuinfo");
    let model = cpuinfo
        .lines()
        .find(|l| l.starts_with("model name"))
        .unwrap_or("");
    let cpus = std::thread::available_parallelism().map_or(0, |n| n.get());
    let text = format!(
        "{} {model} {cpus}",
        read("/proc/sys/kernel/hostname").trim()
    );
    content_hash(text.as_bytes())
}

/// `v` as the hex digits of its bits (exact round trip).
pub(crate) fn hex(v: f64) -> String {
    format!("{:016x}", v.to_bits())
}

/// The value of [`hex`]'s digits.
pub(crate) fn unhex(s: &str) -> Option<f64> {
    u64::from_str_radix(s, 16).ok().map(f64::from_bits)
}

impl AdviceCache {
    /// The cache in `dir`; `recalibrate` ignores the cached step costs (and replaces them).
    pub(crate) fn new(dir: &Path, recalibrate: bool) -> Self {
        let binary = binary_key();
        let machine = content_hash(format!("{binary} {}", machine_key()).as_bytes());
        Self {
            dir: dir.to_path_buf(),
            binary,
            machine,
            recalibrate,
        }
    }

    /// The folder of cached references.
    pub(crate) fn reference_dir(&self) -> PathBuf {
        self.dir.join("reference")
    }

    fn costs_file(&self) -> PathBuf {
        self.dir.join(format!("advice-costs-{}.txt", self.machine))
    }

    fn limits_file(&self) -> PathBuf {
        self.dir.join(format!("advice-limits-{}.txt", self.binary))
    }

    /// The last line of `file` whose first field is `key`, split into its other fields.
    fn lookup(file: &Path, key: &str) -> Option<Vec<String>> {
        let text = std::fs::read_to_string(file).ok()?;
        let mut found: HashMap<&str, &str> = HashMap::new();
        for line in text.lines() {
            if let Some((k, rest)) = line.split_once(' ') {
                found.insert(k, rest);
            }
        }
        found
            .get(key)
            .map(|rest| rest.split(' ').map(str::to_string).collect())
    }

    /// Append `key fields...` to `file` (one short write: safe beside another process).
    /// A cache that cannot be written only costs the next run its time, so errors are ignored.
    fn append(&self, file: &Path, key: &str, fields: &[String]) {
        let _ = std::fs::create_dir_all(&self.dir);
        if let Ok(mut f) = OpenOptions::new().create(true).append(true).open(file) {
            let _ = f.write_all(format!("{key} {}\n", fields.join(" ")).as_bytes());
        }
    }

    /// The calibrated cost under `key` (scene, method, dt, sampling), unless recalibrating.
    pub(crate) fn cost(&self, key: &str) -> Option<Calibration> {
        if self.recalibrate {
            return None;
        }
        let f = Self::lookup(&self.costs_file(), key)?;
        Some(Calibration {
            seconds: unhex(f.first()?)?,
            noise: unhex(f.get(1)?)?,
            newton_per_step: unhex(f.get(2)?)?,
        })
    }

    /// Keep a calibrated cost under `key`.
    pub(crate) fn put_cost(&self, key: &str, c: &Calibration) {
        let fields = [hex(c.seconds), hex(c.noise), hex(c.newton_per_step)];
        self.append(&self.costs_file(), key, &fields);
    }

    fn runs_file(&self) -> PathBuf {
        self.dir.join(format!("advice-runs-{}.txt", self.binary))
    }

    /// The fields of a deterministic run's result under `key` (per binary).
    pub(crate) fn run(&self, key: &str) -> Option<Vec<String>> {
        Self::lookup(&self.runs_file(), key)
    }

    /// Keep a deterministic run's result.
    pub(crate) fn put_run(&self, key: &str, fields: &[String]) {
        self.append(&self.runs_file(), key, fields);
    }

    /// The measured limit under `key` (scene, method, frame, safety, search options).
    pub(crate) fn limit(&self, key: &str) -> Option<Limit> {
        let f = Self::lookup(&self.limits_file(), key)?;
        match f.first()?.as_str() {
            "inf" => Some(Limit::Infinite),
            "na" => Some(Limit::NotApplicable),
            v => unhex(v).map(Limit::Finite),
        }
    }

    /// Keep a measured limit under `key`.
    pub(crate) fn put_limit(&self, key: &str, limit: Limit) {
        let v = match limit {
            Limit::Infinite => "inf".to_string(),
            Limit::NotApplicable => "na".to_string(),
            Limit::Finite(v) => hex(v),
        };
        self.append(&self.limits_file(), key, &[v]);
    }
}

/// One cache key from its parts (a hash, so it holds no spaces).
fn key(parts: &[&str]) -> String {
    content_hash(parts.join("\u{1f}").as_bytes())
}

/// The cache as one advice run on one scene uses it (nothing cached without a directory).
#[derive(Debug, Clone)]
pub(crate) struct SceneCache {
    cache: Option<AdviceCache>,
    /// `scene_hash` of the scene advised on.
    scene: String,
}

impl SceneCache {
    /// The cache of `options` for `scene`.
    pub(crate) fn new(scene: &Scene, options: &AdviceOptions) -> Self {
        Self {
            cache: options
                .cache_dir
                .as_deref()
                .map(|d| AdviceCache::new(d, options.recalibrate)),
            scene: scene_hash(scene),
        }
    }

    /// The folder of cached references, when caching.
    pub(crate) fn reference_dir(&self) -> Option<PathBuf> {
        self.cache.as_ref().map(AdviceCache::reference_dir)
    }

    fn cost_key(&self, method: &str, dt: f64, sampling: &CostSampling) -> String {
        key(&[&self.scene, method, &hex(dt), &format!("{sampling:?}")])
    }

    fn limit_key(&self, method: &str, options: &AdviceOptions) -> String {
        let (frame, safety) = (hex(options.frame), hex(options.safety));
        key(&[
            &self.scene,
            method,
            &frame,
            &safety,
            &format!("{:?}", options.measure),
        ])
    }

    /// The cached calibration of `method` at `dt`.
    pub(crate) fn cost(
        &self,
        method: &str,
        dt: f64,
        sampling: &CostSampling,
    ) -> Option<Calibration> {
        let cache = self.cache.as_ref()?;
        cache.cost(&self.cost_key(method, dt, sampling))
    }

    /// Keep the calibration of `method` at `dt`.
    pub(crate) fn put_cost(&self, method: &str, dt: f64, sampling: &CostSampling, c: &Calibration) {
        if let Some(cache) = &self.cache {
            cache.put_cost(&self.cost_key(method, dt, sampling), c);
        }
    }

    /// The cached result of a deterministic run (`what`, e.g. "accuracy", with the parts that
    /// shape it besides the scene and the binary).
    pub(crate) fn run(&self, what: &str, parts: &[&str]) -> Option<Vec<String>> {
        let cache = self.cache.as_ref()?;
        let mut all = vec![self.scene.as_str(), what];
        all.extend_from_slice(parts);
        cache.run(&key(&all))
    }

    /// Keep the result of a deterministic run.
    pub(crate) fn put_run(&self, what: &str, parts: &[&str], fields: &[String]) {
        if let Some(cache) = &self.cache {
            let mut all = vec![self.scene.as_str(), what];
            all.extend_from_slice(parts);
            cache.put_run(&key(&all), fields);
        }
    }

    /// The cached measured limit of `method` for the frame and safety of `options`.
    pub(crate) fn limit(&self, method: &str, options: &AdviceOptions) -> Option<Limit> {
        let cache = self.cache.as_ref()?;
        cache.limit(&self.limit_key(method, options))
    }

    /// Keep the measured limit of `method`.
    pub(crate) fn put_limit(&self, method: &str, options: &AdviceOptions, limit: Limit) {
        if let Some(cache) = &self.cache {
            cache.put_limit(&self.limit_key(method, options), limit);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn costs_and_limits_read_back_bit_for_bit_and_the_last_entry_wins() {
        let dir =
            std::env::temp_dir().join(format!("timestep-advice-cache-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let cache = AdviceCache::new(&dir, false);
        let c = Calibration {
            seconds: 1.0 / 3.0,
            noise: 0.1,
            newton_per_step: 2.5,
        };
        assert_eq!(cache.cost("a"), None);
        cache.put_cost("a", &c);
        assert_eq!(cache.cost("a"), Some(c));
        let later = Calibration { seconds: 0.2, ..c };
        cache.put_cost("a", &later);
        assert_eq!(cache.cost("a"), Some(later));
        // Recalibrating ignores what is cached.
        assert_eq!(AdviceCache::new(&dir, true).cost("a"), None);
        for (k, l) in [
            ("x", Limit::Finite(1e-3 / 7.0)),
            ("y", Limit::Infinite),
            ("z", Limit::NotApplicable),
        ] {
            cache.put_limit(k, l);
            assert_eq!(cache.limit(k), Some(l));
        }
        assert_eq!(cache.limit("w"), None);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
