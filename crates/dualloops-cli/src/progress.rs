//! Progress on stderr: one spinner line per stage, for a person watching a terminal.
//!
//! `CONTRACT.md` wants progress only when stderr is a terminal, so that logs and pipes
//! get nothing but messages; a disabled [`Progress`] does nothing at all, which lets
//! every stage report to it unconditionally.

use std::io::IsTerminal;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// The running stage's spinner.
struct Running {
    bar: ProgressBar,
    name: String,
    start: Instant,
}

/// One line per stage on stderr, or nothing when disabled.
pub struct Progress {
    enabled: bool,
    /// Whether a finished stage's line stays (with its time) or is cleared.
    keep: bool,
    prefix: String,
    running: Option<Running>,
    /// The running stage's spinner and its line, for [`Progress::detail`].
    detail: Arc<Mutex<Option<(ProgressBar, String)>>>,
}

impl Progress {
    /// Progress on stderr, shown only if stderr is a terminal and not `quiet`.
    pub fn stderr(quiet: bool) -> Self {
        Progress {
            enabled: !quiet && std::io::stderr().is_terminal(),
            keep: true,
            prefix: String::new(),
            running: None,
            detail: Arc::default(),
        }
    }

    /// Clears each stage's line when it ends instead of keeping it: for `bench`, whose
    /// table rows go to stdout and would be interleaved with kept lines on a terminal.
    pub fn transient(mut self) -> Self {
        self.keep = false;
        self
    }

    /// Shows `prefix` before the stage names from now on (e.g. the mesh in `bench`).
    pub fn set_prefix(&mut self, prefix: &str) {
        self.prefix = prefix.to_owned();
    }

    /// Ends the running stage, if any, and starts `name`.
    pub fn stage(&mut self, name: &str) {
        self.finish();
        if !self.enabled {
            return;
        }
        let bar = ProgressBar::new_spinner();
        // The template is a constant; the fallback only guards against a typo in it.
        let style = ProgressStyle::with_template("{spinner} {msg} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner());
        bar.set_style(style);
        let line = format!("{}{name}", self.prefix);
        bar.set_message(line.clone());
        bar.enable_steady_tick(Duration::from_millis(100));
        *lock(&self.detail) = Some((bar.clone(), line));
        self.running = Some(Running {
            bar,
            name: name.to_owned(),
            start: Instant::now(),
        });
    }

    /// What the library reports of the running stage, e.g. `separation: 212 loops
    /// added, 1930 indicators uncut`, shown after the stage's name on its line.
    pub fn detail(&self) -> impl FnMut(&dualloops::watch::Progress) + Send + 'static {
        let detail = Arc::clone(&self.detail);
        move |p| {
            if let Some((bar, line)) = lock(&detail).as_ref() {
                bar.set_message(format!("{line} ({p})"));
            }
        }
    }

    /// Ends the running stage, if any: its line keeps the stage's time, or is cleared.
    pub fn finish(&mut self) {
        *lock(&self.detail) = None;
        let Some(Running { bar, name, start }) = self.running.take() else {
            return;
        };
        if self.keep {
            let style = ProgressStyle::with_template("  {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_spinner());
            bar.set_style(style);
            bar.finish_with_message(format!(
                "{}{name} {:.2} s",
                self.prefix,
                start.elapsed().as_secs_f64()
            ));
        } else {
            bar.finish_and_clear();
        }
    }
}

impl Drop for Progress {
    /// A stage still running when the progress goes away has failed: its spinner is
    /// cleared so that the error message that follows starts on a clean line.
    fn drop(&mut self) {
        if let Some(running) = self.running.take() {
            running.bar.finish_and_clear();
        }
    }
}

/// A poisoned lock (a panic while showing progress) still holds a usable bar.
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}
