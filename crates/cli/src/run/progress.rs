//! The progress line of a long run: on stderr, only when stderr is a terminal, once the run
//! has taken more than [`AFTER`] of wall time (or `TIMESTEP_PROGRESS_AFTER_MS`, which the tests
//! set to 0 so that no test depends on how fast the machine is); redrawn at most every
//! [`REDRAW`], erased when the run ends. Nothing is printed to a pipe or a file, so scripts never
//! see it.
use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};
use timestep_charts::number_format::readable;

/// Wall time after which a run shows its progress line.
pub const AFTER: Duration = Duration::from_secs(1);

/// The environment variable that replaces [`AFTER`] (milliseconds, a whole number).
pub const AFTER_VAR: &str = "TIMESTEP_PROGRESS_AFTER_MS";

/// The wall time after which the line shows: `AFTER_VAR` if it holds a whole number, else
/// [`AFTER`].
fn after() -> Duration {
    std::env::var(AFTER_VAR)
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
        .map_or(AFTER, Duration::from_millis)
}

/// Shortest time between two draws of the line.
pub const REDRAW: Duration = Duration::from_millis(100);

/// Steps between two looks at the clock.
const STRIDE: usize = 64;

/// The progress of one run from `t0` to `t_end`.
pub struct ProgressLine {
    enabled: bool,
    start: Instant,
    after: Duration,
    last_draw: Option<Instant>,
    t0: f64,
    t_end: f64,
}

impl ProgressLine {
    /// A line for a run from `t0` to `t_end` (s), shown only if `wanted` and stderr is a
    /// terminal.
    pub fn new(wanted: bool, t0: f64, t_end: f64) -> Self {
        ProgressLine {
            enabled: wanted && std::io::stderr().is_terminal(),
            start: Instant::now(),
            after: after(),
            last_draw: None,
            t0,
            t_end,
        }
    }

    /// Step `k` reached time `t` (s): draw the line if it is due (no allocation).
    pub fn tick(&mut self, k: usize, t: f64) {
        if !self.enabled || k % STRIDE != 0 {
            return;
        }
        let now = Instant::now();
        let elapsed = now - self.start;
        if elapsed < self.after || self.last_draw.is_some_and(|d| now - d < REDRAW) {
            return;
        }
        self.last_draw = Some(now);
        let done = ((t - self.t0) / (self.t_end - self.t0)).clamp(0.0, 1.0);
        let seconds = elapsed.as_secs_f64();
        let left = if done > 0.0 {
            seconds * (1.0 - done) / done
        } else {
            f64::NAN
        };
        let mut err = std::io::stderr().lock();
        let _ = write!(
            err,
            "\r\x1b[Ktimestep run: t = {} s of {} s ({:.0}%), step {k}, {} s, about {} s left",
            readable(t),
            readable(self.t_end),
            100.0 * done,
            readable(seconds),
            readable(left)
        );
        let _ = err.flush();
    }

    /// Erase the line, if it was drawn.
    pub fn finish(self) {
        if self.last_draw.is_some() {
            let _ = write!(std::io::stderr(), "\r\x1b[K");
        }
    }
}
