//! `report.html` of a study (`smfel sweep`, `smfel compare`): one self-contained page in the
//! study's folder, readable offline in any browser: the command line and the study's
//! dimensions, the config of its first point, its tables (`sweep.csv`; `compare_summary.csv`
//! and `compare.csv`) as sortable HTML tables, the heat maps and figures it drew embedded as
//! data URIs, and per row a link to the point's (cell's) own `report.html` where that run
//! kept one. Inline CSS and one small inline sort script; no network, no framework.
//!
//! Like the run's page ([`super::html`]), the page is built from the files the study wrote,
//! so it says nothing they do not, and it can be rebuilt from a finished study's folder.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Component, Path, PathBuf};

use base64::Engine;

use super::html::{escape, STYLE};

/// The file name of the page, in the study's folder (the same name as a run's page).
pub const STUDY_REPORT_HTML: &str = "report.html";

/// The most rows of one table the page shows; the CSV beside it holds them all.
pub const MAX_TABLE_ROWS: usize = 2000;

/// Which study wrote the folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum StudyKind {
    /// `smfel sweep` (or `smfel sweep merge`): `sweep.csv`, `sweep_heatmap.png`.
    Sweep,
    /// `smfel compare`: `compare_summary.csv`, `compare.csv`, `compare_heatmap.png`,
    /// `compare_errors.png`.
    Compare,
}

/// One table of a study's page: the CSV file it comes from, its heading, and the `class`
/// of each of its rows in the page (one `<tr class="…">` per CSV record).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StudyTable {
    /// The CSV file in the study's folder.
    pub file: &'static str,
    /// The heading above it.
    pub caption: &'static str,
    /// The `id` of the `<table>` and the `class` of its rows.
    pub id: &'static str,
}

impl StudyKind {
    /// The page's title.
    pub fn title(self) -> &'static str {
        match self {
            StudyKind::Sweep => "sweep",
            StudyKind::Compare => "compare",
        }
    }

    /// The tables the page shows, in order, when the folder holds them.
    pub fn tables(self) -> &'static [StudyTable] {
        match self {
            StudyKind::Sweep => &[StudyTable {
                file: "sweep.csv",
                caption: "The points (sweep.csv)",
                id: "sweep",
            }],
            StudyKind::Compare => &[
                StudyTable {
                    file: "compare_summary.csv",
                    caption: "Per scenario and controller, over the seeds (compare_summary.csv)",
                    id: "summary",
                },
                StudyTable {
                    file: "compare.csv",
                    caption: "Per cell and joint (compare.csv)",
                    id: "cells",
                },
            ],
        }
    }

    /// The figures the page embeds, in order, when the folder holds them.
    pub fn figures(self) -> &'static [(&'static str, &'static str)] {
        match self {
            StudyKind::Sweep => &[("sweep_heatmap.png", "Heat map of the two swept keys")],
            StudyKind::Compare => &[
                (
                    "compare_heatmap.png",
                    "Mean RMS e relative to each scenario's best controller",
                ),
                ("compare_errors.png", "Error envelopes per scenario"),
            ],
        }
    }

    /// The columns that name a point of the study, given the first table's header.
    fn dimensions(self, header: &[String]) -> Vec<usize> {
        match self {
            StudyKind::Sweep => {
                let start = header
                    .iter()
                    .position(|h| h == "value")
                    .map_or(0, |i| i + 1);
                let end = header
                    .iter()
                    .position(|h| h == "status")
                    .unwrap_or(header.len());
                (start..end.max(start)).collect()
            }
            StudyKind::Compare => ["controller", "scenario", "seed"]
                .iter()
                .filter_map(|d| header.iter().position(|h| h == d))
                .collect(),
        }
    }
}

/// Why the page could not be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyPageError {
    /// A table of the study could not be read.
    #[error("{}: cannot read the study's table for its report.html: {source}", path.display())]
    Table {
        /// The CSV file.
        path: PathBuf,
        /// Why.
        source: csv::Error,
    },
    /// The page could not be written.
    #[error("{}: cannot write the study's page: {source}", path.display())]
    Write {
        /// The page (or its temporary file).
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// A CSV table read whole: its header and records.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

fn read_table(path: &Path) -> Result<Option<Table>, StudyPageError> {
    if !path.is_file() {
        return Ok(None);
    }
    let err = |source| StudyPageError::Table {
        path: path.to_path_buf(),
        source,
    };
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_path(path)
        .map_err(err)?;
    let header = reader
        .headers()
        .map_err(err)?
        .iter()
        .map(str::to_string)
        .collect();
    let mut rows = Vec::new();
    for record in reader.records() {
        rows.push(record.map_err(err)?.iter().map(str::to_string).collect());
    }
    Ok(Some(Table { header, rows }))
}

/// A number as the page shows it: at most six decimals, or four significant digits in
/// scientific notation for the very small and very large; anything else as written.
fn cell_text(raw: &str) -> String {
    match raw.parse::<f64>() {
        Ok(x) if raw.parse::<i64>().is_err() && x.is_finite() => {
            if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) {
                format!("{x:.4e}")
            } else {
                format!("{x:.6}")
                    .trim_end_matches('0')
                    .trim_end_matches('.')
                    .to_string()
            }
        }
        _ => raw.to_string(),
    }
}

/// `folder` (as a table lists it: relative to the working folder, or absolute) relative to
/// the study's folder `dir`, if it lies inside it.
fn inside(dir: &Path, folder: &str) -> Option<PathBuf> {
    let folder = Path::new(folder);
    let rel = folder
        .strip_prefix(dir)
        .ok()
        .map(Path::to_path_buf)
        .or_else(|| {
            // A table written by another working folder (a merged shard): the last one or two
            // components, when the study's folder holds them.
            let name = folder.file_name()?;
            [PathBuf::from(name), PathBuf::from("cells").join(name)]
                .into_iter()
                .find(|p| dir.join(p).is_dir())
        })?;
    rel.components()
        .all(|c| matches!(c, Component::Normal(_)))
        .then_some(rel)
}

/// Percent-encodes a relative path for an `href` (keeps `/` and the unreserved characters).
fn href(path: &Path) -> String {
    let mut out = String::new();
    for (i, part) in path.components().enumerate() {
        if i > 0 {
            out.push('/');
        }
        for b in part.as_os_str().as_encoded_bytes() {
            match b {
                b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => {
                    out.push(char::from(*b));
                }
                _ => {
                    let _ = write!(out, "%{b:02X}");
                }
            }
        }
    }
    out
}

const SORT_SCRIPT: &str = "document.querySelectorAll('table.sortable').forEach(function(t){\
var b=t.tBodies[0];t.querySelectorAll('th').forEach(function(th,i){\
th.addEventListener('click',function(){var asc=th.getAttribute('data-asc')!=='1';\
th.setAttribute('data-asc',asc?'1':'0');var rows=Array.prototype.slice.call(b.rows);\
rows.sort(function(x,y){var p=x.cells[i].getAttribute('data-v'),q=y.cells[i].getAttribute('data-v'),\
a=parseFloat(p),c=parseFloat(q),d=(isNaN(a)||isNaN(c))?p.localeCompare(q):a-c;\
return asc?d:-d;});rows.forEach(function(r){b.appendChild(r);});});});});";

const STUDY_STYLE: &str =
    "th{cursor:pointer}td.failed,td.diverged,td.interrupted{background:#f8d4d4}\
td.completed{background:#d8f5d8}.wide{overflow-x:auto}";

/// The page of the study in `dir`: `command` is the command line that ran it (shown as
/// given). Reads the study's tables, figures and its points' pages from `dir`.
pub fn study_page(
    dir: &Path,
    kind: StudyKind,
    command: &[String],
) -> Result<String, StudyPageError> {
    let title = format!("smfel {}: {}", kind.title(), dir.display());
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <title>{}</title><style>{STYLE}{STUDY_STYLE}</style></head><body>\n<h1>{}</h1>\n",
        escape(&title),
        escape(&title)
    );
    let mut tables = Vec::new();
    for spec in kind.tables() {
        if let Some(t) = read_table(&dir.join(spec.file))? {
            tables.push((spec, t));
        }
    }
    study_section(&mut h, dir, kind, command, &tables);
    for (name, caption) in kind.figures() {
        if let Ok(bytes) = std::fs::read(dir.join(name)) {
            let _ = writeln!(
                h,
                "<h2>{}</h2>\n<figure><img alt=\"{}\" src=\"data:image/png;base64,{}\">\
                 <figcaption><code>{}</code></figcaption></figure>",
                escape(caption),
                escape(caption),
                base64::engine::general_purpose::STANDARD.encode(bytes),
                escape(name)
            );
        }
    }
    for (spec, table) in &tables {
        table_section(&mut h, dir, spec, table);
    }
    if let Some(config) = first_config(dir, &tables) {
        let _ = writeln!(
            h,
            "<h2>Config of the first point</h2>\n<details><summary>As resolved for the \
             first row's run, its own swept values included (the <code>config</code> of its \
             <code>summary.json</code>).</summary><pre id=\"config\">{}</pre></details>",
            escape(&config)
        );
    }
    let _ = writeln!(h, "<script>{SORT_SCRIPT}</script>\n</body></html>");
    Ok(h)
}

fn study_section(
    h: &mut String,
    dir: &Path,
    kind: StudyKind,
    command: &[String],
    tables: &[(&StudyTable, Table)],
) {
    h.push_str("<h2>Study</h2>\n<table id=\"study\">");
    let _ = write!(
        h,
        "<tr><th>folder</th><td><code>{}</code></td></tr>",
        escape(&dir.display().to_string())
    );
    if !command.is_empty() {
        let _ = write!(
            h,
            "<tr><th>command</th><td><code>{}</code></td></tr>",
            escape(&command.join(" "))
        );
    }
    // The dimensions and their values, from the last table (one row per run).
    if let Some((_, t)) = tables.last() {
        for col in kind.dimensions(&t.header) {
            let mut values: Vec<&str> = Vec::new();
            for row in &t.rows {
                if let Some(v) = row.get(col) {
                    if !values.contains(&v.as_str()) {
                        values.push(v);
                    }
                }
            }
            let _ = write!(
                h,
                "<tr><th>{}</th><td>{}</td></tr>",
                escape(&t.header[col]),
                escape(&values.join(", "))
            );
        }
        let runs = t.header.iter().position(|c| c == "folder").map_or(0, |f| {
            let mut folders: Vec<&str> = t
                .rows
                .iter()
                .filter_map(|r| r.get(f))
                .map(|s| s.as_str())
                .collect();
            folders.sort_unstable();
            folders.dedup();
            folders.len()
        });
        let _ = write!(h, "<tr><th>runs</th><td>{runs}</td></tr>");
    }
    h.push_str("</table>\n");
}

fn table_section(h: &mut String, dir: &Path, spec: &StudyTable, t: &Table) {
    let _ = writeln!(
        h,
        "<h2>{}</h2>\n<p>{} rows{}; click a heading to sort.</p>",
        escape(spec.caption),
        t.rows.len(),
        if t.rows.len() > MAX_TABLE_ROWS {
            format!(
                ", the first {MAX_TABLE_ROWS} shown (all are in {})",
                spec.file
            )
        } else {
            String::new()
        }
    );
    let folder = t.header.iter().position(|c| c == "folder");
    let status = t.header.iter().position(|c| c == "status");
    let _ = write!(
        h,
        "<div class=\"wide\"><table class=\"sortable\" id=\"{}\"><thead><tr>",
        spec.id
    );
    // The run's column (its link) first, where a reader sees it without scrolling.
    let order: Vec<usize> = folder
        .into_iter()
        .chain((0..t.header.len()).filter(|&i| Some(i) != folder))
        .collect();
    for &i in &order {
        let name = if Some(i) == folder {
            "run"
        } else {
            &t.header[i]
        };
        let _ = write!(h, "<th>{}</th>", escape(name));
    }
    h.push_str("</tr></thead><tbody>\n");
    for row in t.rows.iter().take(MAX_TABLE_ROWS) {
        let _ = write!(h, "<tr class=\"{}-row\">", spec.id);
        for &i in &order {
            let raw = row.get(i).map_or("", String::as_str);
            let class = if Some(i) == status {
                format!(" class=\"{}\"", escape(raw))
            } else {
                String::new()
            };
            let shown = if Some(i) == folder {
                run_link(dir, raw)
            } else {
                escape(&cell_text(raw))
            };
            let _ = write!(h, "<td{class} data-v=\"{}\">{shown}</td>", escape(raw));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody></table></div>\n");
}

/// The cell of a run's folder: a link to its `report.html` when it kept one, else its
/// folder (relative to the study's), else the text as written.
fn run_link(dir: &Path, folder: &str) -> String {
    match inside(dir, folder) {
        Some(rel) if dir.join(&rel).join(STUDY_REPORT_HTML).is_file() => format!(
            "<a class=\"report\" href=\"{}/{STUDY_REPORT_HTML}\">{}</a>",
            href(&rel),
            escape(&rel.display().to_string())
        ),
        Some(rel) => escape(&rel.display().to_string()),
        None => escape(folder),
    }
}

/// The resolved config of the first run the last table lists, pretty-printed.
fn first_config(dir: &Path, tables: &[(&StudyTable, Table)]) -> Option<String> {
    let (_, t) = tables.last()?;
    let f = t.header.iter().position(|c| c == "folder")?;
    t.rows.iter().find_map(|row| {
        let rel = inside(dir, row.get(f)?)?;
        let text = std::fs::read_to_string(dir.join(rel).join("summary.json")).ok()?;
        let summary: serde_json::Value = serde_json::from_str(&text).ok()?;
        serde_json::to_string_pretty(summary.get("config")?).ok()
    })
}

/// Writes the page of the study in `dir` (see [`study_page`]) to `dir/report.html`,
/// through a temporary file renamed into place. Returns its path.
pub fn write_study_page(
    dir: &Path,
    kind: StudyKind,
    command: &[String],
) -> Result<PathBuf, StudyPageError> {
    let page = study_page(dir, kind, command)?;
    let path = dir.join(STUDY_REPORT_HTML);
    let tmp = dir.join(".report.html.tmp");
    let err = |p: &Path| {
        let p = p.to_path_buf();
        move |source| StudyPageError::Write { path: p, source }
    };
    let mut file = std::fs::File::create(&tmp).map_err(err(&tmp))?;
    file.write_all(page.as_bytes())
        .and_then(|()| file.sync_all())
        .map_err(err(&tmp))?;
    drop(file);
    std::fs::rename(&tmp, &path).map_err(err(&path))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_shortened_and_other_text_is_kept() {
        assert_eq!(cell_text("0.012345678901"), "0.012346");
        assert_eq!(cell_text("0.0000123456"), "1.2346e-5");
        assert_eq!(cell_text("1000"), "1000");
        assert_eq!(cell_text("completed"), "completed");
        assert_eq!(cell_text("nn.alpha"), "nn.alpha");
        assert_eq!(cell_text("2.50"), "2.5");
    }

    #[test]
    fn links_stay_inside_the_study_and_are_encoded() {
        let dir = Path::new("/s/out");
        assert_eq!(
            inside(dir, "/s/out/a=1,b=2"),
            Some(PathBuf::from("a=1,b=2"))
        );
        assert_eq!(inside(dir, "/s/out/../x"), None);
        assert_eq!(href(Path::new("cells/a b#1")), "cells/a%20b%231");
        assert_eq!(href(Path::new("a=1,b=2")), "a%3D1%2Cb%3D2");
    }

    #[test]
    fn a_sweep_page_has_one_row_per_record_and_links_kept_reports() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let kept = dir.join("x=1");
        std::fs::create_dir(&kept).unwrap();
        std::fs::write(kept.join("report.html"), "<html></html>").unwrap();
        std::fs::write(
            dir.join("sweep.csv"),
            format!(
                "param,value,x,status,rms,folder,error\nx,1,1,completed,0.5,{},\n\
                 x,2,2,failed,,{},boom <b>\n",
                kept.display(),
                dir.join("x=2").display()
            ),
        )
        .unwrap();
        let page = study_page(dir, StudyKind::Sweep, &["smfel".into(), "sweep".into()]).unwrap();
        assert_eq!(page.matches("<tr class=\"sweep-row\">").count(), 2);
        assert_eq!(page.matches("class=\"report\"").count(), 1);
        assert!(page.contains("href=\"x%3D1/report.html\""));
        assert!(page.contains("boom &lt;b&gt;") && !page.contains("<b>"));
        assert!(page.contains("<td class=\"failed\""));
        assert!(page.contains("<tr><th>x</th><td>1, 2</td></tr>"));
        assert!(!page.contains("<img"), "no heat map in the folder");
    }
}
