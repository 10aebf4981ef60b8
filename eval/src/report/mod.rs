//! Report output: tables (Markdown, LaTeX, CSV), SVG plots, and atomic file writes.
//!
//! * [`Table`] holds preformatted cells; [`format`](mod@format) has the study's number styles
//!   (`73.3`, `+20.0 [+6.7, +33.4]`, `73.3/100.0/26.7`).
//! * [`plot`] draws SVG figures without dependencies.
//! * [`write_atomic`] writes any of them so a reader never sees a partial file.
//!
//! ```
//! use vtlift_eval::report::{format::fmt_contrast_pp, Table};
//! use vtlift_eval::stats::Estimate;
//! let mut t = Table::new("Joint-success contrasts", "Percentage points, 95 % CI.", ["Contrast", "ID"]);
//! t.push_row(["Model+G - Reactive+G".to_string(), fmt_contrast_pp(&Estimate { point: 0.2, lo: 0.0667, hi: 0.3337 })]);
//! assert!(t.to_markdown().contains("| Model+G - Reactive+G | +20.0 [+6.7, +33.4] |"));
//! ```

pub mod format;
pub mod html;
pub mod plot;
pub mod table;

pub use table::{latex_escape, Align, Table};
pub use vtlift_files::{write_atomic, FileError as ReportError, Result};
