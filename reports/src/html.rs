//! `report.html`: the report folder as one self-contained page for a
//! browser: the summary lines, the figures beside the paper's, every
//! picture (SVG inline, PNG as a data URI), the role, link and core tables
//! (from the CSV files, so the page and the CSVs never disagree), and links
//! to the traces and files beside it. No script, no style sheet or font
//! from the network: the page opens offline and prints.

use crate::FigureRow;
use base64::Engine as _;
use std::fmt::Write as _;

/// A picture on the page.
#[derive(Clone, Debug)]
pub enum Picture {
    /// SVG text, placed inline.
    Svg(String),
    /// PNG bytes, placed as a data URI.
    Png(Vec<u8>),
}

/// What the page shows.
#[derive(Clone, Debug)]
pub struct Page<'a> {
    /// The run's title.
    pub title: &'a str,
    /// The summary's labelled lines (an empty label continues the line above).
    pub facts: &'a [(String, String)],
    /// The figures beside the paper's.
    pub figures: &'a [FigureRow],
    /// Pictures by name (`heatmap`, `power`, ...), in page order.
    pub pictures: Vec<(String, Picture)>,
    /// Tables by title, as CSV bytes (`roles.csv`, ...).
    pub tables: Vec<(String, Vec<u8>)>,
    /// Files of the folder to link to, with what each is for.
    pub files: Vec<(String, String)>,
}

/// Escape text for HTML.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;").replace('\'', "&#39;")
}

/// An id from a name: letters, digits and dashes.
fn id(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() { c.to_ascii_lowercase() } else { '-' }).collect()
}

const STYLE: &str = "body{font-family:sans-serif;margin:2em;color:#222;max-width:1400px}\
h1{font-size:1.4em}h2{font-size:1.15em;margin-top:2em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;font-size:.85em;margin:.5em 0}td,th{border:1px solid #ddd;padding:2px 6px}\
th{background:#f2f2f2}td.n{text-align:right;font-variant-numeric:tabular-nums}\
dl{display:grid;grid-template-columns:max-content auto;gap:2px 1em}dt{font-weight:bold}dd{margin:0;white-space:pre-wrap;font-family:monospace}\
figure{margin:1em 0}figure svg,figure img{max-width:100%;height:auto;border:1px solid #eee}\
.scroll{overflow-x:auto}";

/// A CSV as an HTML table; numbers right-aligned.
fn table(csv_bytes: &[u8]) -> String {
    let mut rd = csv::Reader::from_reader(csv_bytes);
    let mut s = String::from("<div class=\"scroll\"><table>\n<tr>");
    if let Ok(head) = rd.headers() {
        for h in head {
            let _ = write!(s, "<th>{}</th>", esc(h));
        }
    }
    s.push_str("</tr>\n");
    for rec in rd.records().flatten() {
        s.push_str("<tr>");
        for c in &rec {
            let class = if c.parse::<f64>().is_ok() { " class=\"n\"" } else { "" };
            let _ = write!(s, "<td{class}>{}</td>", esc(c));
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</table></div>\n");
    s
}

/// The page.
pub fn page(p: &Page<'_>) -> String {
    let mut s = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        esc(p.title),
        esc(p.title)
    );
    s.push_str("<section id=\"summary\">\n<h2>Summary</h2>\n<dl>\n");
    let mut open = false;
    for (label, text) in p.facts {
        if label.is_empty() {
            let _ = write!(s, "\n{}", esc(text));
            continue;
        }
        if open {
            s.push_str("</dd>\n");
        }
        let _ = write!(s, "<dt>{}</dt><dd>{}", esc(label), esc(text));
        open = true;
    }
    if open {
        s.push_str("</dd>\n");
    }
    s.push_str("</dl>\n</section>\n");
    if !p.figures.is_empty() {
        s.push_str("<section id=\"figures\">\n<h2>Figures beside the paper's</h2>\n<table>\n<tr><th>figure</th><th>s40</th><th>paper</th></tr>\n");
        for f in p.figures {
            let _ = writeln!(s, "<tr><td>{}</td><td class=\"n\">{}</td><td class=\"n\">{}</td></tr>", esc(&f.name), esc(&f.ours), esc(f.paper.as_deref().unwrap_or("-")));
        }
        s.push_str("</table>\n</section>\n");
    }
    s.push_str("<section id=\"pictures\">\n<h2>Pictures</h2>\n");
    for (name, pic) in &p.pictures {
        let _ = write!(s, "<figure id=\"picture-{}\">\n<figcaption>{}</figcaption>\n", id(name), esc(name));
        match pic {
            Picture::Svg(svg) => s.push_str(svg.trim_start_matches(|c| c != '<')),
            Picture::Png(png) => {
                let _ = write!(s, "<img alt=\"{}\" src=\"data:image/png;base64,{}\">", esc(name), base64::engine::general_purpose::STANDARD.encode(png));
            }
        }
        s.push_str("\n</figure>\n");
    }
    s.push_str("</section>\n");
    for (title, csv_bytes) in &p.tables {
        let _ = write!(s, "<section id=\"table-{}\">\n<h2>{}</h2>\n{}</section>\n", id(title), esc(title), table(csv_bytes));
    }
    if !p.files.is_empty() {
        s.push_str("<section id=\"files\">\n<h2>Files</h2>\n<ul>\n");
        for (f, what) in &p.files {
            let _ = writeln!(s, "<li><a href=\"{}\">{}</a>: {}</li>", esc(f), esc(f), esc(what));
        }
        s.push_str("</ul>\n</section>\n");
    }
    s.push_str("</body>\n</html>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_is_escaped_and_csv_becomes_a_table() {
        let facts = [("run".to_string(), "<b> & \"q\"".to_string()), (String::new(), "more".to_string())];
        let page = page(&Page {
            title: "t<1>",
            facts: &facts,
            figures: &[],
            pictures: vec![("a b".into(), Picture::Png(vec![1, 2, 3]))],
            tables: vec![("cores.csv".into(), b"core,role\n0,x<y\n".to_vec())],
            files: vec![("trace.json".into(), "Perfetto".into())],
        });
        assert!(page.contains("<title>t&lt;1&gt;</title>"));
        assert!(page.contains("<dd>&lt;b&gt; &amp; &quot;q&quot;\nmore</dd>"));
        assert!(page.contains("<figure id=\"picture-a-b\">") && page.contains("data:image/png;base64,AQID"));
        assert!(page.contains("<td class=\"n\">0</td><td>x&lt;y</td>"));
        assert!(page.contains("<a href=\"trace.json\">"));
    }
}
