//! The report's tables as data — a heading, a note, a header and rows of cells, each cell a
//! text with optional links (the recordings of its episodes) — rendered as Markdown for
//! `report.md` and as HTML for `report.html`, so both show the same tables.

/// A link from a cell: its label and a path relative to the results folder.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Link {
    /// What the link reads (`seed0`, with `✗` for a failed episode or one with infractions).
    pub label: String,
    /// The target, relative to the results folder (`recordings/<hash>.rrd`).
    pub href: String,
}

/// One cell.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Cell {
    /// The value as written.
    pub text: String,
    /// Links after it.
    pub links: Vec<Link>,
}

impl From<String> for Cell {
    fn from(text: String) -> Self {
        Self {
            text,
            links: Vec::new(),
        }
    }
}

impl From<&str> for Cell {
    fn from(text: &str) -> Self {
        Self::from(text.to_owned())
    }
}

/// One table with its heading.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// A second-level heading (none for the main table).
    pub heading: Option<String>,
    /// A sentence above the table.
    pub note: Option<String>,
    /// Column names.
    pub header: Vec<String>,
    /// Rows of cells, as many as columns.
    pub rows: Vec<Vec<Cell>>,
}

/// Markdown's `|` inside a cell.
fn md_cell(cell: &Cell) -> String {
    let mut out = cell.text.replace('|', "\\|");
    for l in &cell.links {
        out.push_str(&format!(" [{}]({})", l.label, l.href));
    }
    out
}

impl Table {
    /// The table as Markdown (heading and note first when set).
    pub fn markdown(&self) -> String {
        let mut out = String::new();
        if let Some(h) = &self.heading {
            out.push_str(&format!("\n## {h}\n\n"));
        }
        if let Some(n) = &self.note {
            out.push_str(n);
            out.push_str("\n\n");
        }
        out.push('|');
        for h in &self.header {
            out.push_str(&format!(" {h} |"));
        }
        out.push_str("\n|");
        out.push_str(&"---|".repeat(self.header.len()));
        out.push('\n');
        for row in &self.rows {
            out.push('|');
            for c in row {
                out.push_str(&format!(" {} |", md_cell(c)));
            }
            out.push('\n');
        }
        out
    }

    /// The table as an HTML `<section>` (heading, note, `<table>` with `<thead>`).
    pub fn html(&self) -> String {
        let mut out = String::from("<section>\n");
        if let Some(h) = &self.heading {
            out.push_str(&format!("<h2>{}</h2>\n", escape(h)));
        }
        if let Some(n) = &self.note {
            out.push_str(&format!("<p>{}</p>\n", escape(n)));
        }
        out.push_str("<table>\n<thead><tr>");
        for h in &self.header {
            out.push_str(&format!("<th>{}</th>", escape(h)));
        }
        out.push_str("</tr></thead>\n<tbody>\n");
        for row in &self.rows {
            out.push_str("<tr>");
            for c in row {
                out.push_str("<td>");
                out.push_str(&escape(&c.text));
                for l in &c.links {
                    out.push_str(&format!(
                        " <a href=\"{}\">{}</a>",
                        escape(&l.href),
                        escape(&l.label)
                    ));
                }
                out.push_str("</td>");
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</tbody>\n</table>\n</section>\n");
        out
    }
}

/// Text for HTML (`&`, `<`, `>`, `"`, `'`).
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// Names in order of first appearance.
pub(super) fn unique<'a>(names: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for n in names {
        if !out.iter().any(|o| o == n) {
            out.push(n.to_owned());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Table {
        Table {
            heading: Some("Per <km>".into()),
            note: None,
            header: vec!["a".into(), "b".into()],
            rows: vec![vec![
                "x|y".into(),
                Cell {
                    text: "1/2".into(),
                    links: vec![Link {
                        label: "seed0".into(),
                        href: "recordings/ab.rrd".into(),
                    }],
                },
            ]],
        }
    }

    #[test]
    fn markdown_and_html_show_the_same_cells() {
        let t = table();
        assert_eq!(
            t.markdown(),
            "\n## Per <km>\n\n| a | b |\n|---|---|\n| x\\|y | 1/2 [seed0](recordings/ab.rrd) |\n"
        );
        let h = t.html();
        assert!(h.contains("<h2>Per &lt;km&gt;</h2>"), "{h}");
        assert!(h.contains("<th>a</th><th>b</th>"), "{h}");
        assert!(
            h.contains("<td>x|y</td><td>1/2 <a href=\"recordings/ab.rrd\">seed0</a></td>"),
            "{h}"
        );
    }
}
