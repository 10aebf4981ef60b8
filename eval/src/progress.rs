//! The progress bar of every long loop in this crate: one style, hidden when off.
use indicatif::{ProgressBar, ProgressStyle};

/// A bar over `len` steps drawn with `template` (indicatif syntax), or a hidden one.
pub fn bar(len: usize, on: bool, template: &str) -> ProgressBar {
    let b = if on {
        ProgressBar::new(len as u64)
    } else {
        ProgressBar::hidden()
    };
    b.set_style(
        ProgressStyle::with_template(template)
            .expect("valid template")
            .progress_chars("=> "),
    );
    b
}
