//! Hand-written SVG 1.1 plots: grouped bars with interval whiskers, line plots, scatters.
//!
//! Output is plain text with fixed number formatting (at most two decimals per
//! coordinate), so the same data always gives byte-identical files. Every document has an
//! XML prolog, a `viewBox`, a `<title>`, a white background and a sans-serif font stack
//! (12 px ticks, 13 px axis labels, 15 px bold title). Numeric axes use "nice" ticks
//! (1, 2 or 5 × 10ᵏ steps, Heckbert 1990) that cover the data; axis labels should carry
//! their unit, e.g. `"Normal force (N)"`. Colours are the colour-blind-safe Okabe–Ito
//! palette, by series index.
//!
//! ```
//! use vtlift_eval::report::plot::{LinePlot, Marker, XySeries};
//! let mut p = LinePlot::new("Finger normal force", "Time (s)", "Normal force (N)");
//! p.series.push(XySeries::new("left", vec![(0.0, 0.0), (0.05, 1.2), (0.10, 2.5)]));
//! p.h_markers.push(Marker::new(8.0, "8 N budget"));
//! let svg = p.to_svg();
//! assert!(svg.contains("viewBox=\"0 0 640 400\""));
//! ```

mod axis;
mod bars;
mod lines;
mod scatter;
mod svg;

pub use bars::{BarChart, BarSeries};
pub use lines::{LinePlot, Marker, XySeries};
pub use scatter::ScatterPlot;

#[cfg(test)]
mod tests;
