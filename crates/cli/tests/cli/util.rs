//! Running the `timestep` binary, failing loudly with everything needed to reproduce.
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A finished `timestep` run.
pub struct Run {
    pub args: Vec<String>,
    pub output: Output,
}

impl Run {
    pub fn stdout(&self) -> String {
        String::from_utf8_lossy(&self.output.stdout).into_owned()
    }

    pub fn stderr(&self) -> String {
        String::from_utf8_lossy(&self.output.stderr).into_owned()
    }

    fn describe(&self) -> String {
        format!(
            "command: timestep {}\nstatus: {}\nstdout:\n{}\nstderr:\n{}",
            self.args.join(" "),
            self.output.status,
            self.stdout(),
            self.stderr()
        )
    }

    /// Assert success and return stdout.
    pub fn ok(&self) -> String {
        assert!(
            self.output.status.success(),
            "expected success\n{}",
            self.describe()
        );
        self.stdout()
    }

    /// Assert the failure docs/errors.md promises for bad input (exit code 2, exactly one
    /// line on stderr, starting `error: `) whose stderr contains every needle; return stderr.
    pub fn fails_with(&self, needles: &[&str]) -> String {
        assert_eq!(
            self.output.status.code(),
            Some(2),
            "expected exit code 2\n{}",
            self.describe()
        );
        let err = self.stderr();
        assert!(
            err.starts_with("error: ") && err.ends_with('\n') && err.lines().count() == 1,
            "expected one line on stderr starting `error: `\n{}",
            self.describe()
        );
        for n in needles {
            assert!(err.contains(n), "stderr lacks {n:?}\n{}", self.describe());
        }
        err
    }

    /// Assert what docs/errors.md promises for a diverged run: exit status 3, stderr one
    /// `note:` line naming --allow-divergence; return stdout (the summary or the JSON).
    pub fn exits_diverged(&self) -> String {
        assert_eq!(
            self.output.status.code(),
            Some(3),
            "expected exit status 3 (diverged)\n{}",
            self.describe()
        );
        let err = self.stderr();
        assert!(
            err.starts_with("note: the run diverged")
                && err.contains("--allow-divergence")
                && err.lines().count() == 1,
            "expected one note line on stderr\n{}",
            self.describe()
        );
        self.stdout()
    }

    /// Parse stdout as JSON after asserting success.
    pub fn json(&self) -> serde_json::Value {
        let out = self.ok();
        serde_json::from_str(&out).unwrap_or_else(|e| panic!("bad JSON ({e})\n{}", self.describe()))
    }
}

/// A fresh, empty cache folder (`TIMESTEP_CACHE_DIR`) for one run, so no test reads what
/// another cached and the order of the tests cannot matter.
pub fn fresh_cache_dir() -> PathBuf {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    temp_dir(&format!("cache-{}-{n}", std::process::id()))
}

/// Run `timestep` with `args` in `cwd` (default: a fresh temp dir), with a fresh cache folder.
pub fn timestep_in(cwd: &Path, args: &[&str]) -> Run {
    timestep_cached(cwd, &fresh_cache_dir(), args)
}

/// Run `timestep` with `args` in `cwd`, its cache (`TIMESTEP_CACHE_DIR`) in `cache`.
pub fn timestep_cached(cwd: &Path, cache: &Path, args: &[&str]) -> Run {
    let output = Command::new(env!("CARGO_BIN_EXE_timestep"))
        .args(args)
        .current_dir(cwd)
        .env("TIMESTEP_CACHE_DIR", cache)
        .output()
        .expect("spawn timestep");
    Run {
        args: args.iter().map(|s| s.to_string()).collect(),
        output,
    }
}

/// Run `timestep` with `args` from the crate directory.
pub fn timestep(args: &[&str]) -> Run {
    timestep_in(Path::new(env!("CARGO_MANIFEST_DIR")), args)
}

/// A fresh empty directory under the target dir for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The shipped scenes folder.
pub fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

/// Run `timestep` with `args` from the crate directory, killed (and the test failed) if it
/// has not finished within `limit`: a test of a work bound cannot hang if the bound breaks.
pub fn timestep_within(limit: Duration, args: &[&str]) -> Run {
    let mut child = Command::new(env!("CARGO_BIN_EXE_timestep"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn timestep");
    // Drain both pipes on their own threads so a chatty child never blocks on a full pipe.
    let drain = |mut pipe: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut bytes = Vec::new();
            pipe.read_to_end(&mut bytes).expect("read child output");
            bytes
        })
    };
    let stdout = drain(Box::new(child.stdout.take().unwrap()));
    let stderr = drain(Box::new(child.stderr.take().unwrap()));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for timestep") {
            break status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "timestep {} did not finish within {limit:?}",
                args.join(" ")
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    Run {
        args: args.iter().map(|s| s.to_string()).collect(),
        output: Output {
            status,
            stdout: stdout.join().unwrap(),
            stderr: stderr.join().unwrap(),
        },
    }
}

/// `run --json` of linearized backward Euler on cloth-8 at dt 0.02 s, with `--linear-solver`
/// when given.
pub fn linearized_cloth8_args(linear_solver: Option<&str>) -> Vec<&str> {
    let mut args = vec![
        "run",
        "--scene",
        "cloth-8",
        "--method",
        "linearized-backward-euler",
        "--dt",
        "0.02",
        "--json",
    ];
    if let Some(l) = linear_solver {
        args.extend(["--linear-solver", l]);
    }
    args
}

/// `run --scene scene --method method --dt dt --t-end t_end`, then `extra`.
pub fn run_args<'a>(
    scene: &'a str,
    method: &'a str,
    dt: &'a str,
    t_end: &'a str,
    extra: &[&'a str],
) -> Vec<&'a str> {
    let mut args = vec![
        "run", "--scene", scene, "--method", method, "--dt", dt, "--t-end", t_end,
    ];
    args.extend_from_slice(extra);
    args
}
