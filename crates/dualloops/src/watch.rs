//! Bounding a run's time: a [`Watch`] that the stages poll between units of work (a loop
//! search, a greedy pick, a relaxation pass) and tell what they have done.
//!
//! A watch stops a run when its time limit has passed or when [`Watch::cancel`] was
//! called, from any thread. The stage that sees it returns its error for a stopped run,
//! and the pipeline turns that into one [`Stopped`] that names the stage and its last
//! [`Progress`]. A watch changes no result otherwise: the work between two polls is the
//! same with or without one, so a run that is not stopped gives the same output.

use std::fmt;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use thiserror::Error;

/// What a stage has done so far, e.g. `separation: 212 loops added, 1930 indicators
/// uncut`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Progress {
    /// The part of the stage at work, e.g. `"separation"` or `"relaxation"`.
    pub what: &'static str,
    /// Its counts, each with what it counts, e.g. `(212, "loops added")`.
    pub counts: Vec<(usize, &'static str)>,
}

impl fmt::Display for Progress {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.what)?;
        for (k, (n, label)) in self.counts.iter().enumerate() {
            let sep = if k == 0 { ": " } else { ", " };
            write!(f, "{sep}{n} {label}")?;
        }
        Ok(())
    }
}

/// Why a watched run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// Its time limit passed.
    TimeLimit(Duration),
    /// [`Watch::cancel`] was called.
    Cancelled,
}

/// A run stopped by its [`Watch`], with what it had done.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{}{}", reason_text(.reason), progress_text(.progress))]
pub struct Stopped {
    /// Why.
    pub reason: StopReason,
    /// The last progress a stage reported, if any did.
    pub progress: Option<Progress>,
}

fn reason_text(reason: &StopReason) -> String {
    match reason {
        StopReason::TimeLimit(d) => format!("stopped at the time limit of {} s", seconds(*d)),
        StopReason::Cancelled => "cancelled".to_owned(),
    }
}

fn progress_text(progress: &Option<Progress>) -> String {
    progress
        .as_ref()
        .map_or_else(String::new, |p| format!(" ({p})"))
}

/// A duration in seconds, as short as it is exact: `600`, `0.5`.
fn seconds(d: Duration) -> String {
    d.as_secs_f64().to_string()
}

/// What [`Watch::on_progress`] calls, boxed.
pub type Listener = Box<dyn FnMut(&Progress) + Send>;

struct Inner {
    start: Instant,
    /// When the run must stop, in nanoseconds after `start`; `u64::MAX` for never.
    deadline_ns: AtomicU64,
    /// The time limit that set the deadline, in nanoseconds, for the message.
    limit_ns: AtomicU64,
    cancelled: AtomicBool,
    last: Mutex<Option<Progress>>,
    listener: Mutex<Option<Listener>>,
}

/// A time limit and a cancellation flag that the stages poll, and a listener for their
/// progress. Clones share all three, so that one thread may cancel another's run.
/// [`Watch::default`] is inert: it never stops and records nothing.
#[derive(Clone, Default)]
pub struct Watch {
    inner: Option<Arc<Inner>>,
}

impl fmt::Debug for Watch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.inner {
            None => f.write_str("Watch(inert)"),
            Some(inner) => f
                .debug_struct("Watch")
                .field("limit", &self.limit())
                .field("cancelled", &inner.cancelled.load(Ordering::Relaxed))
                .finish_non_exhaustive(),
        }
    }
}

/// Options that hold a watch compare equal whatever their watches: a watch decides
/// only whether a result is given, never which.
impl PartialEq for Watch {
    fn eq(&self, _: &Watch) -> bool {
        true
    }
}

impl Watch {
    /// A watch with no time limit that stops when cancelled; its clock starts now.
    pub fn new() -> Watch {
        Watch {
            inner: Some(Arc::new(Inner {
                start: Instant::now(),
                deadline_ns: AtomicU64::new(u64::MAX),
                limit_ns: AtomicU64::new(u64::MAX),
                cancelled: AtomicBool::new(false),
                last: Mutex::new(None),
                listener: Mutex::new(None),
            })),
        }
    }

    /// A watch that stops `limit` from now (or when cancelled).
    pub fn with_time_limit(limit: Duration) -> Watch {
        let watch = Watch::new();
        watch.set_time_limit(limit);
        watch
    }

    /// Stops this watch `limit` from now, in place of any earlier limit (no effect on an
    /// inert watch).
    pub fn set_time_limit(&self, limit: Duration) {
        if let Some(inner) = &self.inner {
            let ns = |d: Duration| {
                u64::try_from(d.as_nanos())
                    .unwrap_or(u64::MAX)
                    .min(u64::MAX - 1)
            };
            let deadline = inner.start.elapsed().saturating_add(limit);
            inner.deadline_ns.store(ns(deadline), Ordering::Relaxed);
            inner.limit_ns.store(ns(limit), Ordering::Relaxed);
        }
    }

    /// The last time limit set, if any.
    pub fn limit(&self) -> Option<Duration> {
        let ns = self.inner.as_ref()?.limit_ns.load(Ordering::Relaxed);
        (ns != u64::MAX).then(|| Duration::from_nanos(ns))
    }

    /// Calls `listener` with every progress a stage reports, on the thread that reports
    /// it (no effect on an inert watch). It must not call this watch's [`Watch::report`].
    pub fn on_progress(&self, listener: impl FnMut(&Progress) + Send + 'static) {
        if let Some(inner) = &self.inner {
            *lock(&inner.listener) = Some(Box::new(listener));
        }
    }

    /// Asks every run watched by this watch (or a clone) to stop at its next poll.
    pub fn cancel(&self) {
        if let Some(inner) = &self.inner {
            inner.cancelled.store(true, Ordering::Relaxed);
        }
    }

    /// Why the watched run must stop now, if it must.
    pub fn reason(&self) -> Option<StopReason> {
        let inner = self.inner.as_ref()?;
        if inner.cancelled.load(Ordering::Relaxed) {
            return Some(StopReason::Cancelled);
        }
        let deadline = inner.deadline_ns.load(Ordering::Relaxed);
        let limit = inner.limit_ns.load(Ordering::Relaxed);
        (deadline != u64::MAX && inner.start.elapsed().as_nanos() >= u128::from(deadline))
            .then(|| StopReason::TimeLimit(Duration::from_nanos(limit)))
    }

    /// Whether the watched run must stop now.
    pub fn is_stopped(&self) -> bool {
        self.reason().is_some()
    }

    /// `Err` with why and the last progress when the watched run must stop now.
    pub fn check(&self) -> Result<(), Stopped> {
        match self.reason() {
            None => Ok(()),
            Some(reason) => Err(Stopped {
                reason,
                progress: self.last_progress(),
            }),
        }
    }

    /// Records what a stage has done and tells the listener (no effect on an inert
    /// watch, which builds no [`Progress`]: `progress` is called only on a live one).
    pub fn report(&self, progress: impl FnOnce() -> Progress) {
        let Some(inner) = &self.inner else {
            return;
        };
        let progress = progress();
        if let Some(listener) = lock(&inner.listener).as_mut() {
            listener(&progress);
        }
        *lock(&inner.last) = Some(progress);
    }

    /// The last progress a stage reported.
    pub fn last_progress(&self) -> Option<Progress> {
        lock(&self.inner.as_ref()?.last).clone()
    }
}

/// A poisoned lock (a listener that panicked) still holds usable data.
fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_inert_watch_never_stops_and_records_nothing() {
        let w = Watch::default();
        w.cancel();
        w.set_time_limit(Duration::ZERO);
        w.report(|| unreachable!("an inert watch builds no progress"));
        assert_eq!(w.check(), Ok(()));
        assert_eq!(w.last_progress(), None);
        assert_eq!(w.limit(), None);
    }

    #[test]
    fn a_clone_cancels_the_run_and_the_message_has_the_last_progress() {
        let w = Watch::new();
        let other = w.clone();
        assert!(!w.is_stopped());
        w.report(|| Progress {
            what: "separation",
            counts: vec![(212, "loops added"), (1930, "indicators uncut")],
        });
        other.cancel();
        let stopped = w.check().unwrap_err();
        assert_eq!(stopped.reason, StopReason::Cancelled);
        assert_eq!(
            stopped.to_string(),
            "cancelled (separation: 212 loops added, 1930 indicators uncut)"
        );
    }

    #[test]
    fn a_time_limit_stops_once_passed() {
        let w = Watch::with_time_limit(Duration::from_secs(3600));
        assert!(!w.is_stopped());
        w.set_time_limit(Duration::ZERO);
        let stopped = w.check().unwrap_err();
        assert_eq!(stopped.reason, StopReason::TimeLimit(Duration::ZERO));
        assert_eq!(stopped.to_string(), "stopped at the time limit of 0 s");
        w.set_time_limit(Duration::from_millis(1500));
        assert_eq!(w.limit(), Some(Duration::from_millis(1500)));
        std::thread::sleep(Duration::from_millis(5));
        assert!(!w.is_stopped());
        assert_eq!(seconds(Duration::from_secs(600)), "600");
        assert_eq!(seconds(Duration::from_millis(1500)), "1.5");
    }

    #[test]
    fn the_listener_hears_every_report() {
        let w = Watch::new();
        let heard = Arc::new(Mutex::new(Vec::new()));
        let h = Arc::clone(&heard);
        w.on_progress(move |p| lock(&h).push(p.to_string()));
        for n in 0..3 {
            w.report(|| Progress {
                what: "relaxation",
                counts: vec![(n, "passes")],
            });
        }
        assert_eq!(
            *lock(&heard),
            [
                "relaxation: 0 passes",
                "relaxation: 1 passes",
                "relaxation: 2 passes"
            ]
        );
    }
}
