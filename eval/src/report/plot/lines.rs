//! Multi-series line plots (e.g. fingertip normal force over time) and the numeric x–y
//! frame shared with scatter plots.

use std::fmt::Write as _;

use super::axis::{finite_range, Axis, Scale};
use super::svg::{self, color, escape, hash, num, Anchor, Area, Svg, Swatch, TICK_PX};

/// A named list of `(x, y)` points, drawn in the series colour.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct XySeries {
    /// Legend entry.
    pub name: String,
    /// Points in drawing order. A point with a non-finite coordinate breaks a line (a gap)
    /// and is skipped in a scatter.
    pub points: Vec<(f64, f64)>,
}

impl XySeries {
    /// A series from a name and points.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        XySeries {
            name: name.into(),
            points,
        }
    }
}

/// A labelled dashed reference line, e.g. the 8 N force budget (`y = 8`) or a phase
/// boundary (`x = 2.2` s, the start of policy control).
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// Position in data units along the marker's axis.
    pub at: f64,
    /// Text written next to the line; empty for none.
    pub label: String,
}

impl Marker {
    /// A marker at `at` with a label.
    pub fn new(at: f64, label: impl Into<String>) -> Self {
        Marker {
            at,
            label: label.into(),
        }
    }
}

/// A line plot: one `<path class="series">` per series, a legend, axes with nice ticks.
#[derive(Clone, Debug, PartialEq)]
pub struct LinePlot {
    /// Title above the plot; empty for none.
    pub title: String,
    /// X-axis label with unit (e.g. `"Time (s)"`).
    pub x_label: String,
    /// Y-axis label with unit (e.g. `"Normal force (N)"`).
    pub y_label: String,
    /// The series.
    pub series: Vec<XySeries>,
    /// Horizontal reference lines (`y = at`).
    pub h_markers: Vec<Marker>,
    /// Vertical reference lines (`x = at`).
    pub v_markers: Vec<Marker>,
    /// Fixed x range; `None` covers the data and markers with nice ticks.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` covers the data and markers (plus 4 % headroom at the top)
    /// with nice ticks.
    pub y_range: Option<(f64, f64)>,
    /// Width in px (default 640).
    pub width: f64,
    /// Height in px (default 400).
    pub height: f64,
}

impl LinePlot {
    /// An empty plot of the default size, 640 × 400 px.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        LinePlot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            h_markers: Vec::new(),
            v_markers: Vec::new(),
            x_range: None,
            y_range: None,
            width: 640.0,
            height: 400.0,
        }
    }

    /// The plot as an SVG 1.1 document. Series are clipped to the plot area.
    pub fn to_svg(&self) -> String {
        let frame = XyFrame {
            title: &self.title,
            x_label: &self.x_label,
            y_label: &self.y_label,
            series: &self.series,
            h_markers: &self.h_markers,
            v_markers: &self.v_markers,
            x_range: self.x_range,
            y_range: self.y_range,
            width: self.width,
            height: self.height,
            swatch: Swatch::Line,
        };
        let (mut doc, fr) = frame.draw();
        for (i, s) in self.series.iter().enumerate() {
            let _ = writeln!(
                doc.buf,
                "<path class=\"series\" d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.6\" \
                 stroke-linejoin=\"round\" stroke-linecap=\"round\"><title>{}</title></path>",
                path_data(&s.points, &fr.x, &fr.y),
                color(i),
                escape(&s.name)
            );
        }
        doc.raw("</g>\n");
        doc.finish()
    }
}

/// Path data through the finite points: `M` starts a run, `L` continues it; an isolated
/// point becomes a zero-length segment (`h0`), which round caps draw as a dot.
fn path_data(points: &[(f64, f64)], x: &Scale, y: &Scale) -> String {
    let mut d = String::new();
    let mut run = 0usize;
    let finite = |&(a, b): &(f64, f64)| a.is_finite() && b.is_finite();
    for (i, p) in points.iter().enumerate() {
        if !finite(p) {
            if run == 1 {
                d.push_str("h0");
            }
            run = 0;
            continue;
        }
        let cmd = if run == 0 { 'M' } else { 'L' };
        let _ = write!(d, "{}{} {}", cmd, num(x.at(p.0)), num(y.at(p.1)));
        run += 1;
        if i + 1 == points.len() && run == 1 {
            d.push_str("h0");
        }
    }
    d
}

/// Extend a data range by 4 % at the top, so a maximum (or a marker) on a tick does not sit
/// on the frame's top edge.
pub(crate) fn headroom((lo, hi): (f64, f64)) -> (f64, f64) {
    (lo, hi + 0.04 * (hi - lo))
}

/// The frame both line and scatter plots draw: title, legend, axes, markers, and an open
/// clipped `<g>` for the data (closed by the caller).
pub(crate) struct XyFrame<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub series: &'a [XySeries],
    pub h_markers: &'a [Marker],
    pub v_markers: &'a [Marker],
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub width: f64,
    pub height: f64,
    pub swatch: Swatch,
}

/// Scales of a drawn frame.
pub(crate) struct Frame {
    pub x: Scale,
    pub y: Scale,
}

impl XyFrame<'_> {
    pub fn draw(&self) -> (Svg, Frame) {
        let pts = || self.series.iter().flat_map(|s| s.points.iter());
        let axis = |fixed: Option<(f64, f64)>, data: Option<(f64, f64)>| match fixed {
            Some((lo, hi)) if lo < hi => Axis::fixed(lo, hi, 6),
            _ => {
                let (lo, hi) = data.unwrap_or((0.0, 1.0));
                Axis::covering(lo, hi, 6)
            }
        };
        let xs = pts()
            .map(|p| p.0)
            .chain(self.v_markers.iter().map(|m| m.at));
        let ys = pts()
            .map(|p| p.1)
            .chain(self.h_markers.iter().map(|m| m.at));
        let (xa, ya) = (
            axis(self.x_range, finite_range(xs)),
            axis(self.y_range, finite_range(ys).map(headroom)),
        );

        let names: Vec<&str> = self.series.iter().map(|s| s.name.as_str()).collect();
        let left = svg::left_margin(&ya, self.y_label);
        let right = self.width - 20.0;
        let has_title = !self.title.is_empty();
        let rows = svg::legend_rows(&names, left, right);
        let bottom = self.height - if self.x_label.is_empty() { 30.0 } else { 52.0 };
        let area = Area {
            left,
            top: svg::plot_top(has_title, rows),
            right,
            bottom,
        };
        let x = Scale {
            d0: xa.lo,
            d1: xa.hi,
            r0: area.left,
            r1: area.right,
        };
        let y = Scale {
            d0: ya.lo,
            d1: ya.hi,
            r0: area.bottom,
            r1: area.top,
        };

        let mut doc = Svg::begin(self.width, self.height, self.title);
        svg::title(&mut doc, self.width, self.title);
        svg::legend(
            &mut doc,
            &names,
            self.swatch,
            left,
            right,
            svg::legend_baseline(has_title),
        );
        svg::y_axis(&mut doc, &area, &ya, &y, self.y_label);
        svg::x_axis(&mut doc, &area, &xa, &x, self.x_label);

        let id = format!(
            "clip-{:08x}",
            hash(&[
                self.title,
                self.x_label,
                self.y_label,
                &names.join("\u{1f}")
            ])
        );
        let _ = writeln!(
            doc.buf,
            "<defs><clipPath id=\"{id}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath></defs>",
            num(area.left),
            num(area.top),
            num(area.width()),
            num(area.bottom - area.top)
        );
        doc.raw("<g class=\"markers\">\n");
        let dash = " stroke-dasharray=\"5 4\"";
        for m in self
            .h_markers
            .iter()
            .filter(|m| m.at >= ya.lo && m.at <= ya.hi)
        {
            let py = y.at(m.at);
            doc.line((area.left, py), (area.right, py), "#666666", 1.2, dash);
            doc.text(
                (area.right - 4.0, py - 5.0),
                &m.label,
                Anchor::End,
                TICK_PX,
                " fill=\"#444444\"",
            );
        }
        for m in self
            .v_markers
            .iter()
            .filter(|m| m.at >= xa.lo && m.at <= xa.hi)
        {
            let px = x.at(m.at);
            doc.line((px, area.top), (px, area.bottom), "#666666", 1.2, dash);
            doc.text(
                (px + 4.0, area.top + 14.0),
                &m.label,
                Anchor::Start,
                TICK_PX,
                " fill=\"#444444\"",
            );
        }
        doc.raw("</g>\n");
        let _ = writeln!(doc.buf, "<g class=\"data\" clip-path=\"url(#{id})\">");
        (doc, Frame { x, y })
    }
}
