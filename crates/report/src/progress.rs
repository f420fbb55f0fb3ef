//! Progress bars for the long phases: on a terminal unless `--quiet`, hidden otherwise.
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// Makes one bar per phase, each on its own line (phases run side by side).
#[derive(Debug, Clone)]
pub struct Progress {
    bars: Option<MultiProgress>,
}

impl Progress {
    /// Bars on stderr when `show` and stderr is a terminal.
    pub fn new(show: bool) -> Self {
        Self {
            bars: (show && std::io::stderr().is_terminal()).then(MultiProgress::new),
        }
    }

    /// A bar of `len` units for the phase `message` (hidden when disabled).
    pub fn phase(&self, message: &str, len: usize) -> ProgressBar {
        let Some(bars) = &self.bars else {
            return ProgressBar::hidden();
        };
        let bar = bars.add(ProgressBar::new(len as u64));
        if let Ok(style) = ProgressStyle::with_template("{msg:40} [{bar:30}] {pos}/{len} {elapsed}")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_message(message.to_string());
        bar
    }
}
