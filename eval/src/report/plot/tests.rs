//! Structural tests: every document is well-formed XML, uses only SVG 1.1 elements we
//! expect, and has the parts (bars, whiskers, one path per series, ticks) it should.

use super::*;
use crate::stats::Estimate;

/// One parsed element: name, attributes, direct text, and the names of its ancestors.
#[derive(Debug)]
struct Elem {
    name: String,
    attrs: Vec<(String, String)>,
    text: String,
    ancestors: Vec<String>,
    /// `class` attributes of the ancestors, innermost last.
    ancestor_classes: Vec<String>,
}

impl Elem {
    fn attr(&self, k: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.as_str())
    }
    fn num(&self, k: &str) -> f64 {
        self.attr(k)
            .unwrap_or_else(|| panic!("{} lacks {k}", self.name))
            .parse()
            .unwrap()
    }
    fn class(&self) -> Option<&str> {
        self.attr("class")
    }
}

fn check_entities(s: &str) {
    let mut rest = s;
    while let Some(i) = rest.find('&') {
        rest = &rest[i..];
        let ok = ["&amp;", "&lt;", "&gt;", "&quot;", "&apos;"]
            .iter()
            .any(|e| rest.starts_with(e));
        assert!(ok, "bare & in {s:?}");
        rest = &rest[1..];
    }
    assert!(!s.contains('<'), "< in {s:?}");
}

/// A strict little XML parser for our own output: prolog, balanced tags, quoted unique
/// attributes, valid entities, a single `<svg>` root.
fn parse(doc: &str) -> Vec<Elem> {
    const KNOWN: [&str; 10] = [
        "svg", "title", "rect", "line", "text", "g", "path", "circle", "defs", "clipPath",
    ];
    let body = doc
        .strip_prefix("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n")
        .expect("XML prolog");
    let mut out: Vec<Elem> = Vec::new();
    let mut stack: Vec<(String, usize, String)> = Vec::new(); // name, index in out, class
    let mut rest = body;
    let mut roots = 0;
    while !rest.is_empty() {
        let lt = rest.find('<').unwrap_or(rest.len());
        let text = &rest[..lt];
        check_entities(text);
        if let Some((_, idx, _)) = stack.last() {
            out[*idx].text.push_str(text);
        } else {
            assert!(text.trim().is_empty(), "text outside root: {text:?}");
        }
        rest = &rest[lt..];
        if rest.is_empty() {
            break;
        }
        let gt = rest.find('>').expect("unterminated tag");
        let tag = &rest[1..gt];
        rest = &rest[gt + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            let (open, _, _) = stack.pop().unwrap_or_else(|| panic!("stray </{name}>"));
            assert_eq!(open, name, "</{name}> closes <{open}>");
            continue;
        }
        let self_closing = tag.ends_with('/');
        let tag = tag.trim_end_matches('/');
        let (name, mut attrs_src) = tag.split_once(' ').unwrap_or((tag, ""));
        assert!(KNOWN.contains(&name), "unexpected element <{name}>");
        let mut attrs: Vec<(String, String)> = Vec::new();
        loop {
            attrs_src = attrs_src.trim_start();
            if attrs_src.is_empty() {
                break;
            }
            let eq = attrs_src
                .find("=\"")
                .unwrap_or_else(|| panic!("unquoted attribute in <{tag}>"));
            let key = &attrs_src[..eq];
            assert!(
                key.chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == ':'),
                "bad name {key:?}"
            );
            let after = &attrs_src[eq + 2..];
            let close = after.find('"').expect("unterminated attribute");
            let value = &after[..close];
            check_entities(value);
            assert!(
                attrs.iter().all(|(k, _)| k != key),
                "duplicate {key} in <{name}>"
            );
            attrs.push((key.to_string(), value.to_string()));
            attrs_src = &after[close + 1..];
        }
        if stack.is_empty() {
            roots += 1;
            assert_eq!(name, "svg", "root must be <svg>");
        }
        let class = attrs
            .iter()
            .find(|(k, _)| k == "class")
            .map(|(_, v)| v.clone())
            .unwrap_or_default();
        out.push(Elem {
            name: name.to_string(),
            attrs,
            text: String::new(),
            ancestors: stack.iter().map(|(n, _, _)| n.clone()).collect(),
            ancestor_classes: stack
                .iter()
                .map(|(_, _, c)| c.clone())
                .filter(|c| !c.is_empty())
                .collect(),
        });
        if !self_closing {
            stack.push((name.to_string(), out.len() - 1, class));
        }
    }
    assert!(stack.is_empty(), "unclosed elements: {stack:?}");
    assert_eq!(roots, 1);
    let svg = &out[0];
    assert_eq!(svg.attr("xmlns"), Some("http://www.w3.org/2000/svg"));
    assert_eq!(svg.attr("version"), Some("1.1"));
    let vb: Vec<f64> = svg
        .attr("viewBox")
        .expect("viewBox")
        .split(' ')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(vb[..2], [0.0, 0.0]);
    assert_eq!(vb[2], svg.num("width"));
    assert_eq!(vb[3], svg.num("height"));
    assert!(out
        .iter()
        .any(|e| e.name == "title" && e.ancestors.len() == 1));
    out
}

fn in_class<'a>(elems: &'a [Elem], class: &'a str) -> impl Iterator<Item = &'a Elem> + 'a {
    elems
        .iter()
        .filter(move |e| e.ancestor_classes.iter().any(|c| c == class))
}

/// The y tick labels must be equally spaced multiples of 1, 2 or 5 × 10^k.
fn assert_nice_ticks(labels: &[f64]) {
    assert!(labels.len() >= 3, "{labels:?}");
    let step = labels[1] - labels[0];
    for w in labels.windows(2) {
        assert!(
            ((w[1] - w[0]) - step).abs() < 1e-9 * step.abs().max(1.0),
            "{labels:?}"
        );
    }
    let mantissa = step / 10f64.powf(step.log10().floor());
    assert!(
        [1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-6),
        "step {step}"
    );
    for v in labels {
        assert!(
            (v / step - (v / step).round()).abs() < 1e-6,
            "{v} not a multiple of {step}"
        );
    }
}

fn y_tick_labels(elems: &[Elem]) -> Vec<f64> {
    let mut v: Vec<f64> = in_class(elems, "y-axis")
        .filter(|e| e.name == "text" && e.attr("transform").is_none())
        .map(|e| e.text.parse().unwrap())
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

fn est(point: f64, lo: f64, hi: f64) -> Estimate {
    Estimate { point, lo, hi }
}

fn figure2() -> BarChart {
    let predictors = [
        "Raw vision",
        "Raw VT",
        "Anchored VT",
        "Current-normal persistence",
    ];
    let mut c = BarChart::new(
        "Branch forecast error",
        "MAE (N)",
        predictors.iter().map(|s| s.to_string()).collect(),
    );
    c.x_label = "Predictor".into();
    c.push_series(
        "Absolute peak error",
        vec![
            est(1.2, 1.1, 1.3),
            est(0.371, 0.35, 0.39),
            est(0.364, 0.34, 0.38),
            est(0.371, 0.35, 0.39),
        ],
    );
    c.push_series(
        "Action-effect error",
        vec![
            est(1.408, 1.3, 1.5),
            est(0.338, 0.33, 0.35),
            est(0.336, 0.32, 0.35),
            est(0.413, 0.40, 0.43),
        ],
    );
    c
}

#[test]
fn bar_chart_structure() {
    let c = figure2();
    let svg = c.to_svg();
    assert_eq!(svg, c.to_svg(), "deterministic");
    let elems = parse(&svg);
    let bars: Vec<&Elem> = elems.iter().filter(|e| e.class() == Some("bar")).collect();
    let whiskers = elems
        .iter()
        .filter(|e| e.class() == Some("whisker"))
        .count();
    assert_eq!((bars.len(), whiskers), (8, 8));
    // Each bar has a tooltip title; heights are proportional to values (0 at the baseline).
    assert!(svg.contains("<title>Raw VT / Action-effect error: 0.338 [0.330, 0.350]</title>"));
    let h = |i: usize| bars[i].num("height");
    assert!(
        (h(4) / h(5) - 1.408 / 0.338).abs() < 0.02,
        "{} {}",
        h(4),
        h(5)
    );
    let base = bars[0].num("y") + h(0);
    assert!(bars
        .iter()
        .all(|b| (b.num("y") + b.num("height") - base).abs() < 0.011));
    // Legend: one swatch and name per series; long category names wrap.
    let legend: Vec<&str> = in_class(&elems, "legend")
        .filter(|e| e.name == "text")
        .map(|e| e.text.as_str())
        .collect();
    assert_eq!(legend, ["Absolute peak error", "Action-effect error"]);
    let cats: Vec<&str> = in_class(&elems, "x-axis")
        .filter(|e| e.name == "text")
        .map(|e| e.text.as_str())
        .collect();
    assert!(cats.contains(&"Raw VT") && cats.contains(&"Predictor"));
    assert!(
        !cats.contains(&"Current-normal persistence"),
        "wrapped: {cats:?}"
    );
    let ticks = y_tick_labels(&elems);
    assert_nice_ticks(&ticks);
    assert_eq!(ticks[0], 0.0);
    assert!(*ticks.last().unwrap() >= 1.5);
}

#[test]
fn bar_chart_missing_and_negative_values() {
    let mut c = BarChart::new(
        "Contrasts",
        "Difference (pp)",
        vec!["ID".into(), "Pooled".into()],
    );
    c.push_series(
        "Model+G - FFB",
        vec![est(20.0, 6.7, 33.4), est(f64::NAN, f64::NAN, f64::NAN)],
    );
    c.push_series(
        "WM-RL - IQL",
        vec![est(-7.8, -22.2, 5.6), est(-13.1, -18.9, -7.8)],
    );
    let elems = parse(&c.to_svg());
    assert_eq!(elems.iter().filter(|e| e.class() == Some("bar")).count(), 3);
    assert_eq!(
        elems
            .iter()
            .filter(|e| e.class() == Some("whisker"))
            .count(),
        3
    );
    let ticks = y_tick_labels(&elems);
    assert_nice_ticks(&ticks);
    assert!(ticks[0] <= -22.2 && *ticks.last().unwrap() >= 33.4);
}

#[test]
#[should_panic(expected = "1 values for 2 categories")]
fn bar_series_length_is_checked() {
    BarChart::new("", "", vec!["a".into(), "b".into()]).push_series("s", vec![est(1.0, 0.0, 2.0)]);
}

fn force_traces() -> LinePlot {
    let mut p = LinePlot::new(
        "Finger normal force <ID env 3> & guard",
        "Time (s)",
        "Normal force (N)",
    );
    let trace = |k: f64| {
        (0..151)
            .map(|i| (i as f64 * 0.05, k * (i as f64 * 0.05).sin().abs() * 6.0))
            .collect()
    };
    p.series.push(XySeries::new("left finger", trace(1.0)));
    p.series.push(XySeries::new("right finger", trace(0.9)));
    let mut gap: Vec<(f64, f64)> = trace(0.5);
    gap[40].1 = f64::NAN;
    p.series.push(XySeries::new("model forecast", gap));
    p.h_markers.push(Marker::new(8.0, "8 N budget"));
    p.v_markers.push(Marker::new(2.2, "policy control"));
    p.v_markers.push(Marker::new(6.75, "lowering"));
    p
}

#[test]
fn line_plot_structure() {
    let p = force_traces();
    let svg = p.to_svg();
    assert_eq!(svg, p.to_svg(), "deterministic");
    let elems = parse(&svg);
    // Exactly one path per series and nothing else drawn as a path or polyline.
    let paths: Vec<&Elem> = elems.iter().filter(|e| e.name == "path").collect();
    assert_eq!(paths.len(), 3);
    assert!(paths
        .iter()
        .all(|e| e.class() == Some("series") && e.ancestor_classes.contains(&"data".to_string())));
    let d = paths[2].attr("d").unwrap();
    assert_eq!(d.matches('M').count(), 2, "NaN breaks the line");
    assert_eq!(paths[0].attr("d").unwrap().matches('L').count(), 150);
    // Clipping references a defined clipPath.
    let clip = elems
        .iter()
        .find(|e| e.name == "clipPath")
        .unwrap()
        .attr("id")
        .unwrap();
    assert!(svg.contains(&format!("clip-path=\"url(#{clip})\"")));
    // Axes: nice ticks covering the data and the 8 N marker; labels and units present.
    let ticks = y_tick_labels(&elems);
    assert_nice_ticks(&ticks);
    assert!(*ticks.last().unwrap() >= 8.0);
    let mut xt: Vec<f64> = in_class(&elems, "x-axis")
        .filter(|e| e.name == "text")
        .filter_map(|e| e.text.parse().ok())
        .collect();
    xt.sort_by(f64::total_cmp);
    assert_nice_ticks(&xt);
    assert!(xt[0] <= 0.0 && *xt.last().unwrap() >= 7.5);
    let texts: Vec<&str> = elems
        .iter()
        .filter(|e| e.name == "text")
        .map(|e| e.text.as_str())
        .collect();
    for want in [
        "Time (s)",
        "Normal force (N)",
        "8 N budget",
        "lowering",
        "left finger",
        "model forecast",
    ] {
        assert!(texts.contains(&want), "missing {want}");
    }
    assert!(svg.contains("Finger normal force &lt;ID env 3&gt; &amp; guard"));
}

#[test]
fn line_plot_fixed_ranges_and_isolated_points() {
    let mut p = LinePlot::new("", "x (m)", "y (N)");
    p.series.push(XySeries::new("dot", vec![(0.5, 0.5)]));
    p.series.push(XySeries::new("empty", vec![]));
    p.x_range = Some((0.0, 1.0));
    p.y_range = Some((0.0, 2.0));
    let elems = parse(&p.to_svg());
    let paths: Vec<&Elem> = elems.iter().filter(|e| e.name == "path").collect();
    assert_eq!(paths.len(), 2);
    assert!(paths[0].attr("d").unwrap().ends_with("h0"));
    assert_eq!(paths[1].attr("d"), Some(""));
    let ticks = y_tick_labels(&elems);
    assert_eq!((ticks[0], *ticks.last().unwrap()), (0.0, 2.0));
}

#[test]
fn scatter_structure() {
    let mut s = ScatterPlot::new(
        "Action effects",
        "Executed effect (N)",
        "Predicted effect (N)",
    );
    s.series.push(XySeries::new(
        "VT",
        vec![(0.1, 0.12), (-0.3, -0.2), (0.8, 0.7), (f64::NAN, 1.0)],
    ));
    s.series
        .push(XySeries::new("Vision", vec![(0.1, 0.9), (0.4, -0.6)]));
    s.diagonal = true;
    let svg = s.to_svg();
    let elems = parse(&svg);
    let dots = in_class(&elems, "data")
        .filter(|e| e.name == "circle")
        .count();
    assert_eq!(dots, 5);
    assert!(elems.iter().any(|e| e.class() == Some("diagonal")));
    let ticks = y_tick_labels(&elems);
    assert_nice_ticks(&ticks);
}

#[test]
fn number_formatting_is_fixed() {
    use super::svg::num;
    assert_eq!(num(12.5), "12.5");
    assert_eq!(num(300.0), "300");
    assert_eq!(num(-0.001), "0");
    assert_eq!(num(1.005), "1"); // 1.00499999999999989 in binary
    assert_eq!(num(-2.257), "-2.26");
    assert_eq!(num(f64::NAN), "0");
}

/// `VTLIFT_PLOT_DUMP=<dir> cargo test -p vtlift-eval dump_example_plots` writes the test
/// figures for viewing; without the variable the test only renders them.
#[test]
fn dump_example_plots() {
    let mut scatter = ScatterPlot::new(
        "Action effects",
        "Executed effect (N)",
        "Predicted effect (N)",
    );
    scatter.series.push(XySeries::new(
        "VT",
        (0..40)
            .map(|i| (i as f64 * 0.05 - 1.0, i as f64 * 0.045 - 0.9))
            .collect(),
    ));
    scatter.diagonal = true;
    let figures = [
        ("bars.svg", figure2().to_svg()),
        ("lines.svg", force_traces().to_svg()),
        ("scatter.svg", scatter.to_svg()),
    ];
    for (_, svg) in &figures {
        parse(svg);
    }
    if let Some(dir) = std::env::var_os("VTLIFT_PLOT_DUMP") {
        for (name, svg) in &figures {
            crate::report::write_atomic(std::path::Path::new(&dir).join(name), svg.as_bytes())
                .unwrap();
        }
    }
}
