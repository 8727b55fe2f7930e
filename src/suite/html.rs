//! `report.html`: the report's tables (the same [`Table`](super::tables::Table)s as
//! `report.md`) in one self-contained page — the CSS inline, the charts embedded as base64
//! `data:image/png` URIs, so the file can be mailed or opened anywhere; only the recordings'
//! links point outside it (relative to the results folder, where the page is written). The
//! markup is also well-formed XML (void elements closed), so XML parsers read it.

use base64::Engine as _;

use super::SuiteError;
use super::plots::CHARTS;
use super::report::Report;
use super::tables::escape;

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:2em;color:#222}\
table{border-collapse:collapse;margin:0.5em 0 1.5em}\
th,td{border:1px solid #bbb;padding:0.25em 0.6em;text-align:right;white-space:nowrap}\
th{background:#eee}td:nth-child(-n+4){text-align:left}\
tbody tr:nth-child(even){background:#f7f7f7}img{max-width:100%;display:block;margin:1em 0}\
code{background:#f2f2f2;padding:0 0.2em}";

impl Report {
    /// The page, with `charts` (file name and PNG bytes) embedded after the tables.
    pub fn html(&self, charts: &[(String, Vec<u8>)]) -> String {
        let (title, note) = self.title();
        let mut out = format!(
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n\
             <title>{t}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{t}</h1>\n\
             <p>{n}</p>\n",
            t = escape(&title),
            n = escape(&note)
        );
        for t in self.tables() {
            out.push_str(&t.html());
        }
        let (missing, failures) = self.notes();
        if let Some(m) = missing {
            out.push_str(&format!("<p>{}</p>\n", escape(&m)));
        }
        if !failures.is_empty() {
            out.push_str("<h2>Failed episodes</h2>\n<ul>\n");
            for (id, why) in failures {
                out.push_str(&format!(
                    "<li><code>{}</code>: {}</li>\n",
                    escape(id),
                    escape(why)
                ));
            }
            out.push_str("</ul>\n");
        }
        if !charts.is_empty() {
            out.push_str("<h2>Charts</h2>\n");
        }
        for (name, png) in charts {
            out.push_str(&format!(
                "<figure><img alt=\"{n}\" src=\"data:image/png;base64,{}\"/><figcaption>{n}\
                 </figcaption></figure>\n",
                base64::engine::general_purpose::STANDARD.encode(png),
                n = escape(name)
            ));
        }
        out.push_str("</body>\n</html>\n");
        out
    }

    /// Writes `report.html` into `dir`, atomically, embedding the charts found there (write
    /// them first with [`super::write_charts`]).
    ///
    /// # Errors
    /// [`SuiteError::Results`] when a chart there does not read; [`SuiteError::File`].
    pub fn write_html(&self, dir: &std::path::Path) -> Result<(), SuiteError> {
        let mut charts = Vec::new();
        for name in CHARTS {
            let path = dir.join(name);
            match std::fs::read(&path) {
                Ok(bytes) => charts.push((name.to_owned(), bytes)),
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => {
                    return Err(SuiteError::Results {
                        path,
                        message: e.to_string(),
                    });
                }
            }
        }
        crate::files::write_atomic(&dir.join("report.html"), self.html(&charts).as_bytes())?;
        Ok(())
    }
}
