//! A progress bar for learners that report (phase, step, total, log line), e.g. BC then IQL.
use indicatif::{ProgressBar, ProgressStyle};

/// One bar, restyled and reset whenever the phase changes; log lines print above it (and to
/// stderr when the bar is hidden by `--quiet`).
pub struct PhaseBar {
    bar: ProgressBar,
    phase: String,
    quiet: bool,
}

impl PhaseBar {
    pub fn new(quiet: bool) -> Self {
        let bar = if quiet {
            ProgressBar::hidden()
        } else {
            ProgressBar::new(0)
        };
        PhaseBar {
            bar,
            phase: String::new(),
            quiet,
        }
    }

    pub fn update(&mut self, phase: &str, step: usize, total: usize, log: Option<&str>) {
        if phase != self.phase {
            self.phase = phase.to_string();
            self.bar.set_style(
                ProgressStyle::with_template(&format!(
                    "{phase} [{{bar:30}}] {{pos}}/{{len}} updates, {{elapsed}} elapsed, ETA {{eta}}"
                ))
                .expect("valid template")
                .progress_chars("=> "),
            );
            self.bar.set_length(total as u64);
            self.bar.reset();
        }
        self.bar.set_position(step as u64);
        if let Some(line) = log {
            self.bar.println(line);
            if self.quiet {
                eprintln!("{line}");
            }
        }
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
