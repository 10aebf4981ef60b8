//! The command line's drawing of progress: the libraries send events
//! ([`vtlift_eval::progress::Event`]; the learners' own progress types are adapted in
//! `vtlift_eval::pipeline::learn`) and this module is the only place that draws bars.
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use vtlift_eval::progress::{Event, Progress};
use vtlift_eval::report::format::fmt_duration;

/// Draws a library's events as one bar at a time on stderr; with `quiet`, no bars, and the
/// lines worth keeping ([`Event::Line`]) go to stderr as plain lines. When stderr is not a
/// terminal (a log file, a Slurm job's output) the bars become [`log_lines`].
pub fn bars(quiet: bool) -> Progress {
    if quiet {
        return Progress::new(|e| {
            if let Event::Line(l) = e {
                eprintln!("{l}")
            }
        });
    }
    if !std::io::stderr().is_terminal() {
        return log_lines(LOG_EVERY);
    }
    let current: Mutex<Option<ProgressBar>> = Mutex::new(None);
    Progress::new(move |e| {
        let mut cur = current.lock().unwrap_or_else(|p| p.into_inner());
        match e {
            Event::Start { label, unit, total } => {
                if let Some(b) = cur.take() {
                    b.finish_and_clear();
                }
                *cur = Some(new_bar(label, unit, total));
            }
            Event::Advance(n) => {
                if let Some(b) = cur.as_ref() {
                    b.inc(n as u64)
                }
            }
            Event::Status(s) => {
                if let Some(b) = cur.as_ref() {
                    b.set_message(s.to_string())
                }
            }
            Event::Line(l) => match cur.as_ref() {
                Some(b) => b.println(l),
                None => eprintln!("{l}"),
            },
            Event::Finish => {
                if let Some(b) = cur.take() {
                    // A count stays on screen with its elapsed time; a spinner goes.
                    if b.length().is_some() {
                        b.finish()
                    } else {
                        b.finish_and_clear()
                    }
                }
            }
        }
    })
}

/// A bar over `total` units (0: a spinner with a status message).
fn new_bar(label: &str, unit: &str, total: usize) -> ProgressBar {
    if total == 0 {
        let b = ProgressBar::new_spinner();
        b.set_style(
            ProgressStyle::with_template(&format!("{{spinner}} {label}: {{msg}} ({{elapsed}})"))
                .expect("valid template"),
        );
        b.enable_steady_tick(std::time::Duration::from_millis(200));
        return b;
    }
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    let b = ProgressBar::new(total as u64);
    b.set_style(
        ProgressStyle::with_template(&format!(
            "{label} [{{bar:30}}] {{pos}}/{{len}}{unit}, {{elapsed}} elapsed, ETA {{eta}} {{msg}}"
        ))
        .expect("valid template")
        .progress_chars("=> "),
    );
    b
}

/// How often [`log_lines`] reports a loop that is still running.
const LOG_EVERY: Duration = Duration::from_secs(60);

/// A loop being reported as lines.
struct Logged {
    label: String,
    unit: String,
    total: usize,
    done: usize,
    status: String,
    started: Instant,
    last: Instant,
    /// When the first units were reported and how many were done then: the rate is measured
    /// from there, so a loop resumed at a checkpoint (its first report a jump) gets an honest
    /// ETA.
    base: Option<(Instant, usize)>,
}

impl Logged {
    /// `label: 3/10 units, 1 min 20 s elapsed, ETA 3 min 06 s (status)`.
    fn line(&self) -> String {
        let elapsed = self.started.elapsed();
        let mut l = format!("{}: ", self.label);
        if self.total > 0 {
            l += &format!("{}/{}", self.done, self.total);
            if !self.unit.is_empty() {
                l += &format!(" {}", self.unit);
            }
            l += &format!(", {} elapsed", fmt_duration(elapsed.as_secs_f64()));
            if let Some((t0, d0)) = self.base.filter(|&(_, d0)| self.done > d0) {
                if self.done < self.total {
                    let per = t0.elapsed().as_secs_f64() / (self.done - d0) as f64;
                    let left = Duration::from_secs_f64(per * (self.total - self.done) as f64);
                    l += &format!(", ETA {}", fmt_duration(left.as_secs_f64()));
                }
            }
        } else {
            l += &format!("{} elapsed", fmt_duration(elapsed.as_secs_f64()));
        }
        if !self.status.is_empty() {
            l += &format!(" ({})", self.status);
        }
        l
    }
}

/// Progress for a log rather than a terminal: a line when a loop starts, then one whenever
/// `every` has passed since the last (at the next event), and one when it ends; the lines
/// worth keeping as they come.
pub fn log_lines(every: Duration) -> Progress {
    let current: Mutex<Option<Logged>> = Mutex::new(None);
    Progress::new(move |e| {
        let mut cur = current.lock().unwrap_or_else(|p| p.into_inner());
        match e {
            Event::Start { label, unit, total } => {
                let now = Instant::now();
                let l = Logged {
                    label: label.into(),
                    unit: unit.into(),
                    total,
                    done: 0,
                    status: String::new(),
                    started: now,
                    last: now,
                    base: None,
                };
                eprintln!("{}", l.line());
                *cur = Some(l);
            }
            Event::Advance(_) | Event::Status(_) => {
                if let Some(l) = cur.as_mut() {
                    match e {
                        Event::Advance(n) => {
                            l.done += n;
                            l.base.get_or_insert((Instant::now(), l.done));
                        }
                        Event::Status(s) => l.status = s.to_string(),
                        _ => {}
                    }
                    if l.last.elapsed() >= every {
                        l.last = Instant::now();
                        eprintln!("{}", l.line());
                    }
                }
            }
            Event::Line(text) => eprintln!("{text}"),
            Event::Finish => {
                if let Some(l) = cur.take() {
                    eprintln!("{}", l.line());
                }
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_lines_count_elapsed_and_eta() {
        // Resumed at update 2,000 at the start, 500 more in the 100 s since: 25 min to go.
        let t0 = Instant::now() - Duration::from_secs(100);
        let mut l = Logged {
            label: "IQL v-s1".into(),
            unit: "updates".into(),
            total: 10_000,
            done: 2_500,
            status: "loss 0.12".into(),
            started: t0,
            last: t0,
            base: Some((t0, 2_000)),
        };
        let line = l.line();
        assert!(
            line.starts_with("IQL v-s1: 2500/10000 updates, 1 min 40 s elapsed, ETA 25 min 0"),
            "{line}"
        );
        assert!(line.ends_with(" (loss 0.12)"), "{line}");
        l.total = 0;
        l.status.clear();
        assert_eq!(l.line(), "IQL v-s1: 1 min 40 s elapsed");
    }
}
