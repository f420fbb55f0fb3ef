//! Progress bars for the long phases: on a terminal unless `--quiet`, hidden otherwise.
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// Makes one bar per phase.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    enabled: bool,
}

impl Progress {
    /// Bars on stderr when `show` and stderr is a terminal.
    pub fn new(show: bool) -> Self {
        Self {
            enabled: show && std::io::stderr().is_terminal(),
        }
    }

    /// A bar of `len` units for the phase `message` (hidden when disabled).
    pub fn phase(&self, message: &str, len: usize) -> ProgressBar {
        if !self.enabled {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::new(len as u64);
        if let Ok(style) = ProgressStyle::with_template("{msg:40} [{bar:30}] {pos}/{len} {elapsed}")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(message.to_string());
        bar
    }
}
