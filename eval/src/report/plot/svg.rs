//! A minimal SVG 1.1 text writer and the frame every plot shares (title, legend, axes).
//!
//! Coordinates are written with at most two decimals (trailing zeros trimmed, `-0` as
//! `0`), so output text is identical on every machine.

use std::fmt::Write as _;

use super::axis::{Axis, Scale};

/// Colour-blind-safe palette (Okabe & Ito), cycled by series index.
pub(crate) const PALETTE: [&str; 8] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442",
];

/// Colour of series `i`.
pub(crate) fn color(i: usize) -> &'static str {
    PALETTE[i % PALETTE.len()]
}

/// Font stack: metric-compatible sans-serif faces found on most systems.
const FONT: &str = "DejaVu Sans, Liberation Sans, Arial, Helvetica, sans-serif";
/// Font sizes (px).
pub(crate) const TITLE_PX: f64 = 15.0;
pub(crate) const LABEL_PX: f64 = 13.0;
pub(crate) const TICK_PX: f64 = 12.0;
/// Average glyph advance as a fraction of the font size (for layout estimates).
const ADVANCE: f64 = 0.6;

/// Estimated rendered width (px) of `s` at `px` font size.
pub(crate) fn text_width(s: &str, px: f64) -> f64 {
    s.chars().count() as f64 * px * ADVANCE
}

/// A coordinate with at most two decimals: `12.5`, `300`, `-0.25`.
pub(crate) fn num(x: f64) -> String {
    let s = format!("{:.2}", if x.is_finite() { x } else { 0.0 });
    let s = s.trim_end_matches('0').trim_end_matches('.');
    match s {
        "-0" | "" => "0".to_string(),
        s => s.to_string(),
    }
}

/// Escape text for XML character data and attribute values.
pub(crate) fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\t' && c != '\n' => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// Stable 32-bit FNV-1a hash (for element ids unique per figure).
pub(crate) fn hash(parts: &[&str]) -> u32 {
    let mut h: u32 = 0x811c_9dc5;
    for p in parts {
        for b in p.bytes().chain([0xff]) {
            h ^= b as u32;
            h = h.wrapping_mul(0x0100_0193);
        }
    }
    h
}

/// Text anchoring.
#[derive(Clone, Copy)]
pub(crate) enum Anchor {
    Start,
    Middle,
    End,
}

impl Anchor {
    fn as_str(self) -> &'static str {
        match self {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        }
    }
}

/// An SVG document under construction.
pub(crate) struct Svg {
    pub buf: String,
}

impl Svg {
    /// Open the document: XML prolog, `<svg>` with `viewBox`, `<title>`, white background.
    pub fn begin(width: f64, height: f64, title: &str) -> Svg {
        let (w, h) = (num(width), num(height));
        let mut buf = String::new();
        let _ = write!(
            buf,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
             <svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" \
             width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
             font-family=\"{FONT}\" font-size=\"{}\">\n\
             <title>{}</title>\n\
             <rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>\n",
            num(TICK_PX),
            escape(title)
        );
        Svg { buf }
    }

    /// Close the document.
    pub fn finish(mut self) -> String {
        self.buf.push_str("</svg>\n");
        self.buf
    }

    /// Raw markup (already escaped).
    pub fn raw(&mut self, s: &str) {
        self.buf.push_str(s);
    }

    /// A straight line; `extra` holds further attributes (e.g. a dash pattern).
    pub fn line(
        &mut self,
        (x1, y1): (f64, f64),
        (x2, y2): (f64, f64),
        stroke: &str,
        width: f64,
        extra: &str,
    ) {
        let _ = writeln!(
            self.buf,
            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{stroke}\" stroke-width=\"{}\"{extra}/>",
            num(x1),
            num(y1),
            num(x2),
            num(y2),
            num(width)
        );
    }

    /// A filled rectangle; `extra` holds further attributes.
    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, fill: &str, extra: &str) {
        let _ = writeln!(
            self.buf,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{fill}\"{extra}/>",
            num(x),
            num(y),
            num(w.max(0.0)),
            num(h.max(0.0))
        );
    }

    /// A single-line text element (escaped); `extra` holds further attributes.
    pub fn text(&mut self, (x, y): (f64, f64), s: &str, anchor: Anchor, px: f64, extra: &str) {
        let _ = writeln!(
            self.buf,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"{}\" font-size=\"{}\"{extra}>{}</text>",
            num(x),
            num(y),
            anchor.as_str(),
            num(px),
            escape(s)
        );
    }
}

/// The plot area inside the margins, in pixels.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Area {
    pub left: f64,
    pub top: f64,
    pub right: f64,
    pub bottom: f64,
}

impl Area {
    pub fn width(&self) -> f64 {
        self.right - self.left
    }
}

/// What a legend swatch looks like.
#[derive(Clone, Copy)]
pub(crate) enum Swatch {
    Bar,
    Line,
    Dot,
}

/// Legend entries laid out left to right from `x0`, wrapping at `x_max`; returns the y of
/// the last row. Row height 18 px from `y0` (the first row's text baseline).
pub(crate) fn legend(
    svg: &mut Svg,
    names: &[&str],
    swatch: Swatch,
    x0: f64,
    x_max: f64,
    y0: f64,
) -> f64 {
    let (mut x, mut y) = (x0, y0);
    svg.raw("<g class=\"legend\">\n");
    for (i, name) in names.iter().enumerate() {
        let w = 26.0 + text_width(name, TICK_PX) + 16.0;
        if x > x0 && x + w > x_max {
            x = x0;
            y += 18.0;
        }
        let c = color(i);
        match swatch {
            Swatch::Bar => svg.rect(x, y - 10.0, 18.0, 10.0, c, ""),
            Swatch::Line => svg.line((x, y - 4.0), (x + 20.0, y - 4.0), c, 2.0, ""),
            Swatch::Dot => {
                let _ = writeln!(
                    svg.buf,
                    "<circle cx=\"{}\" cy=\"{}\" r=\"3.5\" fill=\"{c}\"/>",
                    num(x + 9.0),
                    num(y - 4.0)
                );
            }
        }
        svg.text((x + 26.0, y), name, Anchor::Start, TICK_PX, "");
        x += w;
    }
    svg.raw("</g>\n");
    y
}

/// Number of legend rows `legend` will use (for layout before drawing).
pub(crate) fn legend_rows(names: &[&str], x0: f64, x_max: f64) -> usize {
    if names.is_empty() {
        return 0;
    }
    let (mut x, mut rows) = (x0, 1);
    for name in names {
        let w = 26.0 + text_width(name, TICK_PX) + 16.0;
        if x > x0 && x + w > x_max {
            x = x0;
            rows += 1;
        }
        x += w;
    }
    rows
}

/// Title (centred at the top).
pub(crate) fn title(svg: &mut Svg, width: f64, text: &str) {
    if !text.is_empty() {
        svg.text(
            (width / 2.0, 22.0),
            text,
            Anchor::Middle,
            TITLE_PX,
            " font-weight=\"bold\"",
        );
    }
}

/// Width of the widest tick label of `axis`.
pub(crate) fn tick_label_width(axis: &Axis) -> f64 {
    axis.ticks()
        .iter()
        .map(|&t| text_width(&axis.label(t), TICK_PX))
        .fold(0.0, f64::max)
}

/// Left axis: grid lines, ticks with labels, the axis line and the rotated axis label.
pub(crate) fn y_axis(svg: &mut Svg, area: &Area, axis: &Axis, scale: &Scale, label: &str) {
    svg.raw("<g class=\"y-axis\">\n");
    for t in axis.ticks() {
        let y = scale.at(t);
        svg.line((area.left, y), (area.right, y), "#e6e6e6", 1.0, "");
        svg.line((area.left - 5.0, y), (area.left, y), "#333333", 1.0, "");
        svg.text(
            (area.left - 8.0, y + 4.0),
            &axis.label(t),
            Anchor::End,
            TICK_PX,
            "",
        );
    }
    svg.line(
        (area.left, area.top),
        (area.left, area.bottom),
        "#333333",
        1.0,
        "",
    );
    if !label.is_empty() {
        let x = area.left - 14.0 - tick_label_width(axis) - 6.0;
        let y = (area.top + area.bottom) / 2.0;
        let rot = format!(" transform=\"rotate(-90 {} {})\"", num(x), num(y));
        svg.text((x, y), label, Anchor::Middle, LABEL_PX, &rot);
    }
    svg.raw("</g>\n");
}

/// Bottom numeric axis: ticks with labels, the axis line and the axis label.
pub(crate) fn x_axis(svg: &mut Svg, area: &Area, axis: &Axis, scale: &Scale, label: &str) {
    svg.raw("<g class=\"x-axis\">\n");
    for t in axis.ticks() {
        let x = scale.at(t);
        svg.line((x, area.top), (x, area.bottom), "#f0f0f0", 1.0, "");
        svg.line((x, area.bottom), (x, area.bottom + 5.0), "#333333", 1.0, "");
        svg.text(
            (x, area.bottom + 19.0),
            &axis.label(t),
            Anchor::Middle,
            TICK_PX,
            "",
        );
    }
    svg.line(
        (area.left, area.bottom),
        (area.right, area.bottom),
        "#333333",
        1.0,
        "",
    );
    if !label.is_empty() {
        svg.text(
            ((area.left + area.right) / 2.0, area.bottom + 40.0),
            label,
            Anchor::Middle,
            LABEL_PX,
            "",
        );
    }
    svg.raw("</g>\n");
}

/// Left margin that fits the y tick labels and the rotated y label.
pub(crate) fn left_margin(axis: &Axis, label: &str) -> f64 {
    let label_room = if label.is_empty() {
        0.0
    } else {
        LABEL_PX + 8.0
    };
    14.0 + tick_label_width(axis) + label_room + 4.0
}

/// Baseline of the first legend row.
pub(crate) fn legend_baseline(has_title: bool) -> f64 {
    if has_title {
        48.0
    } else {
        26.0
    }
}

/// Top of the plot area below the title and `rows` legend rows.
pub(crate) fn plot_top(has_title: bool, rows: usize) -> f64 {
    let title = if has_title { 34.0 } else { 12.0 };
    title + 18.0 * rows as f64 + 10.0
}
