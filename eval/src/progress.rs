//! Progress of this crate's long loops, reported to whoever runs them: the libraries send
//! [`Event`]s through a [`Progress`] handle, and the command line draws them as bars (no
//! terminal code in the libraries).
use std::fmt;
use std::sync::Arc;

/// What a long loop reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event<'a> {
    /// A loop over `total` units begins; `label` names it (e.g. "collecting"), `unit` its
    /// units ("episodes"; empty when the count says enough).
    Start {
        /// What the loop does.
        label: &'a str,
        /// What it counts.
        unit: &'a str,
        /// How many units it will do (0: unknown).
        total: usize,
    },
    /// `n` more units are done.
    Advance(usize),
    /// What the loop is doing now (shown beside the count, replaced by the next status).
    Status(&'a str),
    /// A line worth keeping (printed above the bar).
    Line(&'a str),
    /// The loop is over.
    Finish,
}

type Sink = dyn Fn(Event<'_>) + Send + Sync;

/// Where a loop's [`Event`]s go: a shared callback, or nowhere ([`Progress::none`], the
/// default). Cheap to clone; safe to call from worker threads.
#[derive(Clone, Default)]
pub struct Progress(Option<Arc<Sink>>);

impl fmt::Debug for Progress {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(if self.0.is_some() {
            "Progress(on)"
        } else {
            "Progress(none)"
        })
    }
}

impl Progress {
    /// Reports nothing.
    pub fn none() -> Self {
        Progress(None)
    }

    /// Sends every event to `sink`.
    pub fn new(sink: impl Fn(Event<'_>) + Send + Sync + 'static) -> Self {
        Progress(Some(Arc::new(sink)))
    }

    /// Whether anyone listens.
    pub fn is_on(&self) -> bool {
        self.0.is_some()
    }

    /// Sends one event.
    pub fn send(&self, e: Event<'_>) {
        if let Some(s) = &self.0 {
            s(e)
        }
    }

    /// [`Event::Start`].
    pub fn start(&self, label: &str, unit: &str, total: usize) {
        self.send(Event::Start { label, unit, total })
    }

    /// [`Event::Advance`] by one.
    pub fn inc(&self) {
        self.send(Event::Advance(1))
    }

    /// [`Event::Status`].
    pub fn status(&self, s: &str) {
        self.send(Event::Status(s))
    }

    /// [`Event::Line`].
    pub fn line(&self, s: &str) {
        self.send(Event::Line(s))
    }

    /// [`Event::Finish`].
    pub fn finish(&self) {
        self.send(Event::Finish)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn a_progress_handle_forwards_events_and_none_drops_them() {
        let seen = Arc::new(Mutex::new(Vec::<String>::new()));
        let s = seen.clone();
        let p = Progress::new(move |e| s.lock().unwrap().push(format!("{e:?}")));
        assert!(p.is_on());
        p.start("collecting", "episodes", 3);
        p.clone().inc();
        p.line("kept");
        p.finish();
        assert_eq!(
            *seen.lock().unwrap(),
            [
                r#"Start { label: "collecting", unit: "episodes", total: 3 }"#,
                "Advance(1)",
                r#"Line("kept")"#,
                "Finish"
            ]
        );
        let off = Progress::none();
        assert!(!off.is_on());
        off.inc();
        assert_eq!(format!("{off:?}"), "Progress(none)");
    }
}
