//! Grouped bar chart with interval whiskers (study Figure 2: per predictor, absolute force
//! error and action-effect error with 95 % intervals).

use std::fmt::Write as _;

use super::axis::{finite_range, Axis, Scale};
use super::svg::{
    self, color, escape, num, text_width, Anchor, Area, Svg, Swatch, LABEL_PX, TICK_PX,
};
use crate::stats::Estimate;

/// One bar per category, drawn in one colour, with a whisker from `lo` to `hi`.
#[derive(Clone, Debug, PartialEq)]
pub struct BarSeries {
    /// Legend entry (e.g. `"Absolute peak error"`).
    pub name: String,
    /// One estimate per category; a `NaN` point leaves the bar out, `NaN` bounds leave the
    /// whisker out.
    pub values: Vec<Estimate>,
}

/// A grouped bar chart: categories along x, one bar per series in each group.
#[derive(Clone, Debug, PartialEq)]
pub struct BarChart {
    /// Title above the chart; empty for none.
    pub title: String,
    /// Label under the category names (e.g. `"Predictor"`); empty for none.
    pub x_label: String,
    /// Y-axis label with unit (e.g. `"MAE (N)"`).
    pub y_label: String,
    /// Category names along x (wrapped at spaces to fit their group).
    pub categories: Vec<String>,
    /// The series; each has one value per category.
    pub series: Vec<BarSeries>,
    /// Width in px (default 640).
    pub width: f64,
    /// Height in px (default 400).
    pub height: f64,
}

impl BarChart {
    /// An empty chart of the default size, 640 × 400 px.
    pub fn new(
        title: impl Into<String>,
        y_label: impl Into<String>,
        categories: Vec<String>,
    ) -> Self {
        BarChart {
            title: title.into(),
            x_label: String::new(),
            y_label: y_label.into(),
            categories,
            series: Vec::new(),
            width: 640.0,
            height: 400.0,
        }
    }

    /// Add a series (one estimate per category).
    ///
    /// # Panics
    /// If `values` does not have one entry per category.
    pub fn push_series(&mut self, name: impl Into<String>, values: Vec<Estimate>) {
        let name = name.into();
        assert_eq!(
            values.len(),
            self.categories.len(),
            "bar series {name:?}: {} values for {} categories",
            values.len(),
            self.categories.len()
        );
        self.series.push(BarSeries { name, values });
    }

    /// The chart as an SVG 1.1 document. The y axis always includes 0 and every whisker
    /// (with 4 % headroom);
    /// bars are `<rect class="bar">` with a `<title>` tooltip, whiskers `<path class="whisker">`.
    pub fn to_svg(&self) -> String {
        let values = self
            .series
            .iter()
            .flat_map(|s| s.values.iter().flat_map(|e| [e.point, e.lo, e.hi]));
        let (lo, hi) =
            super::lines::headroom(finite_range(values.chain([0.0])).unwrap_or((0.0, 1.0)));
        let axis = Axis::covering(lo, hi, 6);

        let names: Vec<&str> = self.series.iter().map(|s| s.name.as_str()).collect();
        let left = svg::left_margin(&axis, &self.y_label);
        let right = self.width - 16.0;
        let n_cat = self.categories.len().max(1);
        let group = (right - left) / n_cat as f64;
        let wrapped: Vec<Vec<String>> = self
            .categories
            .iter()
            .map(|c| wrap(c, group - 6.0, TICK_PX))
            .collect();
        let lines = wrapped.iter().map(Vec::len).max().unwrap_or(0) as f64;
        let x_label_room = if self.x_label.is_empty() { 0.0 } else { 22.0 };
        let top = svg::plot_top(
            !self.title.is_empty(),
            svg::legend_rows(&names, left, right),
        );
        let area = Area {
            left,
            top,
            right,
            bottom: self.height - 14.0 - 15.0 * lines - x_label_room,
        };
        let scale = Scale {
            d0: axis.lo,
            d1: axis.hi,
            r0: area.bottom,
            r1: area.top,
        };

        let mut doc = Svg::begin(self.width, self.height, &self.title);
        svg::title(&mut doc, self.width, &self.title);
        svg::legend(
            &mut doc,
            &names,
            Swatch::Bar,
            left,
            right,
            svg::legend_baseline(!self.title.is_empty()),
        );
        svg::y_axis(&mut doc, &area, &axis, &scale, &self.y_label);
        if axis.lo < 0.0 {
            let y0 = scale.at(0.0);
            doc.line((area.left, y0), (area.right, y0), "#333333", 1.0, "");
        }

        let n_series = self.series.len().max(1) as f64;
        let bar = 0.8 * group / n_series;
        for (si, s) in self.series.iter().enumerate() {
            let _ = writeln!(doc.buf, "<g class=\"series\" fill=\"{}\">", color(si));
            for (ci, e) in s.values.iter().enumerate() {
                let x = area.left + ci as f64 * group + 0.1 * group + si as f64 * bar;
                if e.point.is_finite() {
                    let (y0, y1) = (scale.at(0.0), scale.at(e.point));
                    let tip = format!(
                        "{} / {}: {} [{}, {}]",
                        self.categories[ci],
                        s.name,
                        fmt3(e.point),
                        fmt3(e.lo),
                        fmt3(e.hi)
                    );
                    let _ = writeln!(
                        doc.buf,
                        "<rect class=\"bar\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"><title>{}</title></rect>",
                        num(x),
                        num(y0.min(y1)),
                        num(bar),
                        num((y0 - y1).abs()),
                        escape(&tip)
                    );
                }
                if e.lo.is_finite() && e.hi.is_finite() {
                    let (cx, cap) = (x + bar / 2.0, (bar * 0.2).min(6.0));
                    let (ylo, yhi) = (scale.at(e.lo), scale.at(e.hi));
                    let _ = writeln!(
                        doc.buf,
                        "<path class=\"whisker\" d=\"M{} {}V{}M{} {}H{}M{} {}H{}\" fill=\"none\" stroke=\"#222222\" stroke-width=\"1.2\"/>",
                        num(cx), num(ylo), num(yhi),
                        num(cx - cap), num(ylo), num(cx + cap),
                        num(cx - cap), num(yhi), num(cx + cap)
                    );
                }
            }
            doc.raw("</g>\n");
        }

        doc.raw("<g class=\"x-axis\">\n");
        doc.line(
            (area.left, area.bottom),
            (area.right, area.bottom),
            "#333333",
            1.0,
            "",
        );
        for (ci, lines) in wrapped.iter().enumerate() {
            let cx = area.left + (ci as f64 + 0.5) * group;
            for (li, line) in lines.iter().enumerate() {
                doc.text(
                    (cx, area.bottom + 18.0 + 15.0 * li as f64),
                    line,
                    Anchor::Middle,
                    TICK_PX,
                    "",
                );
            }
        }
        if !self.x_label.is_empty() {
            let y = self.height - 10.0;
            doc.text(
                ((area.left + area.right) / 2.0, y),
                &self.x_label,
                Anchor::Middle,
                LABEL_PX,
                "",
            );
        }
        doc.raw("</g>\n");
        doc.finish()
    }
}

/// Three decimals for tooltips.
fn fmt3(x: f64) -> String {
    crate::report::format::fmt_fixed(x, 3)
}

/// Greedy word wrap so each line's estimated width stays within `max_px` (a single long
/// word keeps its own line).
pub(crate) fn wrap(s: &str, max_px: f64, px: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in s.split_whitespace() {
        match lines.last_mut() {
            Some(line) if text_width(&format!("{line} {word}"), px) <= max_px => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}
