//! The command line's drawing of progress: the libraries send events
//! ([`vtlift_eval::progress::Event`]; the learners' own progress types are adapted in
//! `vtlift_eval::pipeline::learn`) and this module is the only place that draws bars.
use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressStyle};
use vtlift_eval::progress::{Event, Progress};

/// Draws a library's events as one bar at a time on stderr; with `quiet`, no bars, and the
/// lines worth keeping ([`Event::Line`]) go to stderr as plain lines.
pub fn bars(quiet: bool) -> Progress {
    if quiet {
        return Progress::new(|e| {
            if let Event::Line(l) = e {
                eprintln!("{l}")
            }
        });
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
