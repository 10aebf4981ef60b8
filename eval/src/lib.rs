//! vtlift's experiments: policies × conditions, statistics, forecasts, branches, the stress
//! test, tables and reports.
//!
//! * [`pipeline`]: the whole study as one resumable run (what `vtlift reproduce` runs), and
//!   the learners as jobs ([`pipeline::learn`]);
//! * [`collect`]: the collection episodes as MCAP recordings; [`conditions`]: condition sets
//!   by name; [`methods`]: method names → policies; [`selector`]: the model-assisted selector;
//! * [`runner`]: methods × conditions in parallel, resumable by provenance;
//! * [`tables`]: Tables 1 and 3 and the seed table from episode records, beside the study's
//!   numbers; [`stats`]: the bootstrap, intervals and conformal radii behind them;
//! * [`forecast`]: Table 2; [`branches`]: Figure 2's executed branches; [`stress`]: the
//!   tactile residual stress test;
//! * [`diff`] and [`calibrate`]: rapier against MuJoCo, episode by episode;
//! * [`report`]: tables (Markdown, LaTeX, CSV), SVG plots and atomic writes; [`explorer`]:
//!   self-contained episode pages and the run report; [`frames`]: camera frames as PNG;
//! * [`progress`]: how the long loops report (the command line draws the bars); [`Error`]:
//!   the crate's error at its boundary.
#![warn(missing_docs)]
pub mod branches;
pub mod calibrate;
pub mod collect;
pub mod conditions;
pub mod diff;
mod error;
pub mod explorer;
pub mod forecast;
pub mod frames;
pub mod methods;
pub mod pipeline;
pub mod progress;
pub mod report;
pub mod runner;
pub mod selector;
pub mod stats;
pub mod stress;
pub mod tables;

pub use error::Error;
