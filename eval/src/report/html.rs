//! The run report: `RUN_DIR/report/index.html`, one self-contained page built from the run's
//! own `summary.md` (stage times, the headline, Tables 1–3 with the study beside them where
//! comparable) and links to episode-explorer pages of chosen conditions.
//!
//! Markdown is converted by [`markdown_to_html`], which reads exactly what vtlift writes
//! (headings, pipe tables, lists, quotes, bold, paragraphs), not Markdown at large.

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// `**bold**` and `` `code` `` inside an escaped line.
fn inline(s: &str) -> String {
    let mut out = String::new();
    let mut bold = false;
    let mut code = false;
    let e = escape(s);
    let mut rest = e.as_str();
    while let Some(i) = rest.find(['*', '`']) {
        out.push_str(&rest[..i]);
        if rest[i..].starts_with("**") {
            out.push_str(if bold { "</b>" } else { "<b>" });
            bold = !bold;
            rest = &rest[i + 2..];
        } else if rest[i..].starts_with('`') {
            out.push_str(if code { "</code>" } else { "<code>" });
            code = !code;
            rest = &rest[i + 1..];
        } else {
            out.push('*');
            rest = &rest[i + 1..];
        }
    }
    out.push_str(rest);
    if bold {
        out.push_str("</b>");
    }
    if code {
        out.push_str("</code>");
    }
    out
}

fn cells(line: &str) -> Vec<&str> {
    let t = line.trim();
    let t = t.strip_prefix('|').unwrap_or(t);
    let t = t.strip_suffix('|').unwrap_or(t);
    t.split('|').map(str::trim).collect()
}

/// vtlift's Markdown as HTML.
pub fn markdown_to_html(md: &str) -> String {
    let mut html = String::new();
    let lines: Vec<&str> = md.lines().collect();
    let mut i = 0;
    let mut para: Vec<String> = Vec::new();
    let flush = |para: &mut Vec<String>, html: &mut String| {
        if !para.is_empty() {
            html.push_str(&format!("<p>{}</p>\n", para.join(" ")));
            para.clear();
        }
    };
    while i < lines.len() {
        let l = lines[i];
        if l.trim().is_empty() {
            flush(&mut para, &mut html);
        } else if let Some(h) = l.strip_prefix("# ") {
            flush(&mut para, &mut html);
            html.push_str(&format!("<h1>{}</h1>\n", inline(h)));
        } else if let Some(h) = l.strip_prefix("## ") {
            flush(&mut para, &mut html);
            html.push_str(&format!("<h2>{}</h2>\n", inline(h)));
        } else if let Some(q) = l.strip_prefix("> ") {
            flush(&mut para, &mut html);
            html.push_str(&format!("<blockquote>{}</blockquote>\n", inline(q)));
        } else if l.starts_with("- ") {
            flush(&mut para, &mut html);
            html.push_str("<ul>\n");
            while i < lines.len() && lines[i].starts_with("- ") {
                html.push_str(&format!("<li>{}</li>\n", inline(&lines[i][2..])));
                i += 1;
            }
            html.push_str("</ul>\n");
            continue;
        } else if l.trim_start().starts_with('|') {
            flush(&mut para, &mut html);
            html.push_str("<table>\n");
            let mut row = 0;
            while i < lines.len() && lines[i].trim_start().starts_with('|') {
                let c = cells(lines[i]);
                let separator = c
                    .iter()
                    .all(|x| !x.is_empty() && x.chars().all(|ch| matches!(ch, '-' | ':')));
                if !separator {
                    let tag = if row == 0 { "th" } else { "td" };
                    html.push_str("<tr>");
                    for x in c {
                        html.push_str(&format!("<{tag}>{}</{tag}>", inline(x)));
                    }
                    html.push_str("</tr>\n");
                    row += 1;
                }
                i += 1;
            }
            html.push_str("</table>\n");
            continue;
        } else {
            para.push(inline(l));
        }
        i += 1;
    }
    flush(&mut para, &mut html);
    html
}

/// The report page: `body_md` (the run's summary) as HTML, the run's own SVG figures inline
/// (`(caption, svg)`), and links to explorer pages (`(href, label)`), with a `?selftest` that
/// checks every table, figure and link is there.
pub fn report_html(
    title: &str,
    body_md: &str,
    figures: &[(String, String)],
    explorers: &[(String, String)],
) -> String {
    let mut figure_section = String::new();
    if !figures.is_empty() {
        figure_section.push_str("<h2 id=\"figures\">Figures</h2>\n");
    }
    for (caption, svg) in figures {
        // The SVG is vtlift's own; only its XML declaration is dropped to inline it.
        let svg = svg
            .trim_start()
            .strip_prefix("<?xml")
            .map_or(svg.as_str(), |rest| {
                rest.split_once("?>").map_or(rest, |(_, body)| body)
            });
        figure_section.push_str(&format!(
            "<figure class=\"run\">{}<figcaption>{}</figcaption></figure>\n",
            svg.trim(),
            inline(caption)
        ));
    }
    let mut links = String::new();
    for (href, label) in explorers {
        links.push_str(&format!(
            "<li><a class=\"explorer\" href=\"{}\">{}</a></li>\n",
            escape(href),
            escape(label)
        ));
    }
    let explorer_section = if explorers.is_empty() {
        String::new()
    } else {
        format!("<h2>Episode explorer</h2>\n<p>Every method of the run on chosen conditions, in sync: camera, per-finger substep forces against the budget, height, actions.</p>\n<ul>\n{links}</ul>\n")
    };
    format!(
        r#"<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ font: 14px/1.45 system-ui, sans-serif; margin: 20px 32px; color: #222; background: #fafafa; max-width: 1200px; }}
h1 {{ font-size: 22px; }} h2 {{ font-size: 18px; margin-top: 28px; border-bottom: 1px solid #ddd; }}
table {{ border-collapse: collapse; margin: 8px 0; background: #fff; font-size: 13px; }}
th, td {{ border: 1px solid #ddd; padding: 3px 8px; text-align: right; }}
th:first-child, td:first-child {{ text-align: left; }}
tr:nth-child(even) td {{ background: #f6f8fa; }}
blockquote {{ border-left: 4px solid #c00; margin: 8px 0; padding: 4px 12px; background: #fff3f3; }}
code {{ background: #eee; padding: 0 3px; }}
figure.run {{ display: inline-block; margin: 8px 16px 8px 0; background: #fff; border: 1px solid #ddd; padding: 6px; }}
figure.run svg {{ max-width: 100%; height: auto; }}
figcaption {{ font-size: 12px; color: #555; max-width: 720px; }}
#selftest {{ font-family: monospace; color: #777; }}
</style></head>
<body>
{body}
{figure_section}{explorer_section}<div id="selftest"></div>
<script>
"use strict";
if (location.search.includes("selftest")) {{
  const fails = [];
  if (document.querySelectorAll("table").length === 0) fails.push("no table");
  for (const t of document.querySelectorAll("table")) if (t.rows.length < 2) fails.push("an empty table");
  if (document.querySelectorAll("a.explorer").length !== {n}) fails.push("explorer links missing");
  const figs = document.querySelectorAll("figure.run svg");
  if (figs.length !== {nf}) fails.push("figures missing");
  for (const f of figs) if (!(f.getBoundingClientRect().width > 0)) fails.push("a figure has no size");
  document.getElementById("selftest").textContent = fails.length ? "fail: " + fails.join("; ") : "pass";
}}
</script>
</body></html>
"#,
        title = escape(title),
        body = markdown_to_html(body_md),
        n = explorers.len(),
        nf = figures.len(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vtlifts_markdown_becomes_html() {
        let md = "# T\n\n> **NOT EVIDENCE: x**\n\n## Table 1\n\n**Title**\n\n| a | b |\n| :--- | ---: |\n| x<y | 1 |\n\nA caption\nwith `code`.\n\n- one\n- two\n";
        let h = markdown_to_html(md);
        assert!(h.contains("<h1>T</h1>"));
        assert!(h.contains("<blockquote><b>NOT EVIDENCE: x</b></blockquote>"));
        assert!(h.contains("<tr><th>a</th><th>b</th></tr>"));
        assert!(h.contains("<tr><td>x&lt;y</td><td>1</td></tr>"));
        assert!(!h.contains(":---"));
        assert!(h.contains("<p>A caption with <code>code</code>.</p>"));
        assert!(h.contains("<ul>\n<li>one</li>\n<li>two</li>\n</ul>"));
    }
}
