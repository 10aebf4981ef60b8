//! A small table model with Markdown, LaTeX (booktabs) and CSV writers.

use serde::{Deserialize, Serialize};

/// Horizontal alignment of a column.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Align {
    /// Left aligned (`l`, `:---`).
    Left,
    /// Centred (`c`, `:---:`).
    Center,
    /// Right aligned (`r`, `---:`).
    Right,
}

/// A table of preformatted cells (see [`super::format`] for the number styles).
///
/// Cells are plain text; each writer escapes what its format needs. Rows shorter than the
/// widest row or the header are padded with empty cells.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Short title (Markdown: bold line above; LaTeX: first sentence of the caption).
    pub title: String,
    /// Longer description (Markdown: paragraph below; LaTeX: rest of the caption).
    pub caption: String,
    /// LaTeX `\label` (e.g. `tab:control`); empty for none. Written verbatim.
    pub label: String,
    /// Column headings.
    pub header: Vec<String>,
    /// Per-column alignment; missing entries default to left for the first column and
    /// right for the others (numbers).
    pub align: Vec<Align>,
    /// Body rows.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// An empty table with a title, caption and header.
    pub fn new<S: Into<String>>(
        title: impl Into<String>,
        caption: impl Into<String>,
        header: impl IntoIterator<Item = S>,
    ) -> Self {
        Table {
            title: title.into(),
            caption: caption.into(),
            header: header.into_iter().map(Into::into).collect(),
            ..Table::default()
        }
    }

    /// Removes every column whose heading starts with `prefix` (case-insensitive), e.g. the
    /// study's reference columns where a run is not comparable with it.
    pub fn drop_columns(&mut self, prefix: &str) {
        let p = prefix.to_lowercase();
        let keep: Vec<bool> = (0..self.n_cols())
            .map(|k| {
                !self
                    .header
                    .get(k)
                    .is_some_and(|h| h.to_lowercase().starts_with(&p))
            })
            .collect();
        let filter = |v: &mut Vec<String>| {
            let mut k = 0;
            v.retain(|_| {
                k += 1;
                keep.get(k - 1).copied().unwrap_or(true)
            });
        };
        filter(&mut self.header);
        self.rows.iter_mut().for_each(filter);
        let mut k = 0;
        self.align.retain(|_| {
            k += 1;
            keep.get(k - 1).copied().unwrap_or(true)
        });
    }

    /// Append a row.
    pub fn push_row<S: Into<String>>(&mut self, row: impl IntoIterator<Item = S>) {
        self.rows.push(row.into_iter().map(Into::into).collect());
    }

    /// Number of columns: the widest of the header and the rows.
    pub fn n_cols(&self) -> usize {
        self.rows
            .iter()
            .map(Vec::len)
            .chain([self.header.len()])
            .max()
            .unwrap_or(0)
    }

    /// The alignment of column `c` (explicit, or the default described on [`Table::align`]).
    pub fn column_align(&self, c: usize) -> Align {
        match self.align.get(c) {
            Some(&a) => a,
            None if c == 0 => Align::Left,
            None => Align::Right,
        }
    }

    fn padded<'a>(&self, row: &'a [String]) -> impl Iterator<Item = &'a str> {
        let n = self.n_cols();
        row.iter()
            .map(String::as_str)
            .chain(std::iter::repeat(""))
            .take(n)
    }

    /// GitHub-flavoured Markdown: `**title**`, a pipe table with alignment markers, and the
    /// caption as a paragraph below. `|` in cells is escaped, line breaks become spaces.
    pub fn to_markdown(&self) -> String {
        let cell = |s: &str| s.replace('|', "\\|").replace(['\r', '\n'], " ");
        let line = |cells: Vec<String>| format!("| {} |\n", cells.join(" | "));
        let mut out = String::new();
        if !self.title.is_empty() {
            out += &format!("**{}**\n\n", self.title.replace(['\r', '\n'], " "));
        }
        out += &line(self.padded(&self.header).map(cell).collect());
        let rule = (0..self.n_cols())
            .map(|c| match self.column_align(c) {
                Align::Left => ":---".to_string(),
                Align::Center => ":---:".to_string(),
                Align::Right => "---:".to_string(),
            })
            .collect();
        out += &line(rule);
        for row in &self.rows {
            out += &line(self.padded(row).map(cell).collect());
        }
        if !self.caption.is_empty() {
            out += &format!("\n{}\n", self.caption);
        }
        out
    }

    /// A LaTeX `table` float with a booktabs `tabular` (`\toprule`, `\midrule`,
    /// `\bottomrule`; needs `\usepackage{booktabs}`). The caption is the title and caption
    /// joined (a period is added after a title without final punctuation). All text is
    /// escaped by [`latex_escape`].
    pub fn to_latex(&self) -> String {
        let spec: String = (0..self.n_cols())
            .map(|c| match self.column_align(c) {
                Align::Left => 'l',
                Align::Center => 'c',
                Align::Right => 'r',
            })
            .collect();
        let row = |cells: &[String]| {
            let cells: Vec<String> = self.padded(cells).map(latex_escape).collect();
            format!("{} \\\\\n", cells.join(" & "))
        };
        let mut out = String::from("\\begin{table}[t]\n\\centering\n");
        let caption = match (self.title.is_empty(), self.caption.is_empty()) {
            (true, true) => String::new(),
            (false, true) => self.title.clone(),
            (true, false) => self.caption.clone(),
            (false, false) if self.title.ends_with(['.', ':', '?', '!']) => {
                format!("{} {}", self.title, self.caption)
            }
            (false, false) => format!("{}. {}", self.title, self.caption),
        };
        if !caption.is_empty() {
            out += &format!("\\caption{{{}}}\n", latex_escape(&caption));
        }
        if !self.label.is_empty() {
            out += &format!("\\label{{{}}}\n", self.label);
        }
        out += &format!("\\begin{{tabular}}{{{spec}}}\n\\toprule\n");
        out += &row(&self.header);
        out += "\\midrule\n";
        for r in &self.rows {
            out += &row(r);
        }
        out += "\\bottomrule\n\\end{tabular}\n\\end{table}\n";
        out
    }

    /// CSV per RFC 4180: the header line, then the rows; fields containing `,`, `"`, CR or
    /// LF are quoted with inner quotes doubled; lines end in CRLF. Title and caption are not
    /// written.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        for r in std::iter::once(&self.header).chain(&self.rows) {
            let fields: Vec<String> = self.padded(r).map(csv_field).collect();
            out += &fields.join(",");
            out += "\r\n";
        }
        out
    }
}

/// One CSV field, quoted only when needed (RFC 4180 §2.6–2.7).
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\r', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Escape plain text for LaTeX text mode: the ten special characters
/// (`\ { } $ & % # _ ^ ~`), a leading `[` (which `\\` would read as a length), line breaks
/// (become spaces) and a few Unicode symbols common in our tables (`−`, `×`, `±`, `≤`,
/// `≥`, `α`, `δ`, `Δ`, `μ`, which become math).
pub fn latex_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    if s.starts_with('[') {
        out.push_str("{}");
    }
    for ch in s.chars() {
        match ch {
            '\\' => out.push_str("\\textbackslash{}"),
            '{' => out.push_str("\\{"),
            '}' => out.push_str("\\}"),
            '$' => out.push_str("\\$"),
            '&' => out.push_str("\\&"),
            '%' => out.push_str("\\%"),
            '#' => out.push_str("\\#"),
            '_' => out.push_str("\\_"),
            '^' => out.push_str("\\textasciicircum{}"),
            '~' => out.push_str("\\textasciitilde{}"),
            '\r' | '\n' => out.push(' '),
            '−' => out.push_str("$-$"),
            '×' => out.push_str("$\\times$"),
            '±' => out.push_str("$\\pm$"),
            '≤' => out.push_str("$\\leq$"),
            '≥' => out.push_str("$\\geq$"),
            'α' => out.push_str("$\\alpha$"),
            'δ' => out.push_str("$\\delta$"),
            'Δ' => out.push_str("$\\Delta$"),
            'μ' => out.push_str("$\\mu$"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Table {
        let mut t = Table::new(
            "Executed outcomes (%)",
            "J/L/V per domain.",
            ["Method", "n", "ID"],
        );
        t.push_row(["FFB", "1", "73.3/100.0/26.7"]);
        t.push_row(["Model+guard", "3", "93.3/100.0/6.7"]);
        t
    }

    #[test]
    fn study_columns_can_be_dropped() {
        let mut t = Table::new(
            "t",
            "c",
            ["Method", "ID", "study ID", "Pooled", "Study pooled"],
        );
        t.push_row(["a", "1", "2", "3", "4"]);
        t.drop_columns("study");
        assert_eq!(t.header, ["Method", "ID", "Pooled"]);
        assert_eq!(t.rows[0], ["a", "1", "3"]);
    }

    #[test]
    fn markdown_layout() {
        let md = sample().to_markdown();
        let want = "**Executed outcomes (%)**\n\n\
                    | Method | n | ID |\n\
                    | :--- | ---: | ---: |\n\
                    | FFB | 1 | 73.3/100.0/26.7 |\n\
                    | Model+guard | 3 | 93.3/100.0/6.7 |\n\
                    \nJ/L/V per domain.\n";
        assert_eq!(md, want);
        let mut t = Table::new("", "", ["a|b"]);
        t.push_row(["x\ny", "extra"]);
        assert_eq!(
            t.to_markdown(),
            "| a\\|b |  |\n| :--- | ---: |\n| x y | extra |\n"
        );
    }

    #[test]
    fn latex_booktabs_and_escaping() {
        let mut t = sample();
        t.label = "tab:control".into();
        t.align = vec![Align::Left, Align::Center];
        t.push_row(["WM_RL & co", "3", "[+1.1, +14.4] 50%"]);
        let tex = t.to_latex();
        let want = "\\begin{table}[t]\n\\centering\n\
                    \\caption{Executed outcomes (\\%). J/L/V per domain.}\n\
                    \\label{tab:control}\n\
                    \\begin{tabular}{lcr}\n\\toprule\n\
                    Method & n & ID \\\\\n\\midrule\n\
                    FFB & 1 & 73.3/100.0/26.7 \\\\\n\
                    Model+guard & 3 & 93.3/100.0/6.7 \\\\\n\
                    WM\\_RL \\& co & 3 & {}[+1.1, +14.4] 50\\% \\\\\n\
                    \\bottomrule\n\\end{tabular}\n\\end{table}\n";
        assert_eq!(tex, want);
        assert_eq!(
            latex_escape("a\\b{c}$#^~"),
            "a\\textbackslash{}b\\{c\\}\\$\\#\\textasciicircum{}\\textasciitilde{}"
        );
        assert_eq!(latex_escape("VT − V"), "VT $-$ V");
    }

    #[test]
    fn latex_caption_punctuation() {
        let mut t = Table::new("Contrasts:", "ID and pooled", ["a"]);
        assert!(t.to_latex().contains("\\caption{Contrasts: ID and pooled}"));
        t.caption.clear();
        assert!(t.to_latex().contains("\\caption{Contrasts:}"));
        t.title.clear();
        assert!(!t.to_latex().contains("\\caption"));
    }

    #[test]
    fn csv_quotes_only_when_needed() {
        let mut t = Table::new("ignored", "ignored", ["contrast", "ID"]);
        t.push_row(["Model+G - FFB", "+20.0 [+6.7, +33.4]"]);
        t.push_row(["say \"hi\"", "line\nbreak"]);
        t.push_row(["short"]);
        assert_eq!(
            t.to_csv(),
            "contrast,ID\r\nModel+G - FFB,\"+20.0 [+6.7, +33.4]\"\r\n\"say \"\"hi\"\"\",\"line\nbreak\"\r\nshort,\r\n"
        );
    }
}
