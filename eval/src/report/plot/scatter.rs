//! Scatter plots (e.g. predicted versus executed action effects), optionally with `y = x`.

use std::fmt::Write as _;

use super::axis::finite_range;
use super::lines::{Marker, XyFrame, XySeries};
use super::svg::{color, escape, num, Swatch};

/// A scatter plot: one `<g class="series">` of `<circle>`s per series.
#[derive(Clone, Debug, PartialEq)]
pub struct ScatterPlot {
    /// Title above the plot; empty for none.
    pub title: String,
    /// X-axis label with unit.
    pub x_label: String,
    /// Y-axis label with unit.
    pub y_label: String,
    /// The series; non-finite points are skipped.
    pub series: Vec<XySeries>,
    /// Draw the identity line `y = x` over the common range (for predicted vs actual).
    pub diagonal: bool,
    /// Fixed x range; `None` covers the data with nice ticks.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` covers the data with nice ticks.
    pub y_range: Option<(f64, f64)>,
    /// Width in px (default 480).
    pub width: f64,
    /// Height in px (default 420).
    pub height: f64,
}

impl ScatterPlot {
    /// An empty plot of the default size, 480 × 420 px.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        ScatterPlot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            diagonal: false,
            x_range: None,
            y_range: None,
            width: 480.0,
            height: 420.0,
        }
    }

    /// The plot as an SVG 1.1 document. With [`ScatterPlot::diagonal`] and no fixed ranges,
    /// both axes cover the union of the x and y data so the identity line is the diagonal
    /// of a common range.
    pub fn to_svg(&self) -> String {
        let (mut x_range, mut y_range) = (self.x_range, self.y_range);
        if self.diagonal && x_range.is_none() && y_range.is_none() {
            let all = self
                .series
                .iter()
                .flat_map(|s| s.points.iter().flat_map(|p| [p.0, p.1]));
            if let Some((lo, hi)) = finite_range(all) {
                let a = super::axis::Axis::covering(lo, hi, 6);
                x_range = Some((a.lo, a.hi));
                y_range = x_range;
            }
        }
        let frame = XyFrame {
            title: &self.title,
            x_label: &self.x_label,
            y_label: &self.y_label,
            series: &self.series,
            h_markers: &[] as &[Marker],
            v_markers: &[],
            x_range,
            y_range,
            width: self.width,
            height: self.height,
            swatch: Swatch::Dot,
        };
        let (mut doc, fr) = frame.draw();
        if self.diagonal {
            let lo = fr.x.d0.max(fr.y.d0);
            let hi = fr.x.d1.min(fr.y.d1);
            if lo < hi {
                let dash = " stroke-dasharray=\"3 3\" class=\"diagonal\"";
                doc.line(
                    (fr.x.at(lo), fr.y.at(lo)),
                    (fr.x.at(hi), fr.y.at(hi)),
                    "#888888",
                    1.0,
                    dash,
                );
            }
        }
        for (i, s) in self.series.iter().enumerate() {
            let _ = writeln!(
                doc.buf,
                "<g class=\"series\" fill=\"{}\" fill-opacity=\"0.8\"><title>{}</title>",
                color(i),
                escape(&s.name)
            );
            for &(x, y) in s
                .points
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
            {
                let _ = writeln!(
                    doc.buf,
                    "<circle cx=\"{}\" cy=\"{}\" r=\"2.5\"/>",
                    num(fr.x.at(x)),
                    num(fr.y.at(y))
                );
            }
            doc.raw("</g>\n");
        }
        doc.raw("</g>\n");
        doc.finish()
    }
}
