//! `report.html`: a run's, a sweep's and a compare study's one self-contained page, loaded in
//! a real browser (Debian's headless Chromium, installed by scripts/setup.sh): no console
//! message, no request to the network (read from Chromium's net log), one row per claim of
//! `summary.json` (per row of the study's tables), every embedded figure a PNG that decodes,
//! a screenshot that is not blank; `--no-report` writes no page and changes nothing else.

use std::path::Path;
use std::process::Command;

use base64::Engine;

mod common;
use common::run as smfel;

fn run(dir: &Path, extra: &[&str]) {
    let mut args = vec![
        "run",
        "models/two_link.xml",
        "--duration",
        "1.5",
        "--no-baseline",
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let out = smfel(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn chromium(args: &[&str], page: &Path) -> std::process::Output {
    Command::new("chromium")
        .args([
            "--headless=old",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
        ])
        .args(["--enable-logging=stderr", "--log-level=0"])
        .args(args)
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium (Debian's chromium, scripts/setup.sh)")
}

/// Loads `page` in Chromium and returns its DOM after the scripts ran; fails on a console
/// message or on any request the page made (Chromium's own background requests have no
/// origin in its net log; the page's have the page's, `null` for a file).
fn load_page(page: &Path) -> String {
    let netlog = page.with_file_name("netlog.json");
    let dom = chromium(
        &["--dump-dom", &format!("--log-net-log={}", netlog.display())],
        page,
    );
    assert!(
        dom.status.success(),
        "{}",
        String::from_utf8_lossy(&dom.stderr)
    );
    let log = String::from_utf8_lossy(&dom.stderr);
    assert!(
        !log.contains(":CONSOLE"),
        "console messages:\n{}",
        log.lines()
            .filter(|l| l.contains(":CONSOLE"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    let net: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&netlog).unwrap()).expect("a net log");
    let requests: Vec<String> = net["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|e| {
            let p = e.get("params")?;
            let initiator = p.get("initiator")?.as_str()?;
            (initiator != "not an origin").then(|| format!("{initiator} -> {}", p["url"]))
        })
        .collect();
    assert!(requests.is_empty(), "the page made requests: {requests:?}");
    String::from_utf8_lossy(&dom.stdout).into_owned()
}

/// Every image embedded in `page` decodes as a PNG of a real size; returns how many.
fn embedded_pngs(page: &str) -> usize {
    let images: Vec<&str> = page
        .split("data:image/png;base64,")
        .skip(1)
        .map(|rest| &rest[..rest.find('"').unwrap()])
        .collect();
    for b64 in &images {
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(b64)
            .unwrap();
        let (w, h, _) = png_size(&bytes);
        assert!(w > 100 && h > 100);
    }
    images.len()
}

fn png_size(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("PNG data that decodes");
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

#[test]
fn a_runs_page_loads_in_chromium_with_every_claim_and_figure() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    run(&dir, &[]);
    let page_path = dir.join("report.html");
    let page = std::fs::read_to_string(&page_path).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let claims = summary["claims"].as_array().unwrap();
    assert!(claims.len() > 5);

    // Self-contained: no script, no stylesheet or image from elsewhere.
    for needle in ["<script", "<link", "http://", "https://", "src=\"//"] {
        assert!(!page.contains(needle), "the page holds {needle:?}");
    }
    // Every embedded image is a PNG that decodes, and both paper figures are there.
    assert_eq!(embedded_pngs(&page), 2, "Fig. 4 and Fig. 5");

    let dom_text = load_page(&page_path);
    assert_eq!(
        dom_text.matches("<tr class=\"claim\">").count(),
        claims.len(),
        "one claims row per claim of summary.json"
    );
    let fails = claims.iter().filter(|c| c["pass"] == false).count();
    assert_eq!(dom_text.matches("class=\"fail\"").count(), fails);

    let shot = tmp.path().join("shot.png");
    let s = chromium(
        &[
            "--window-size=1000,1400",
            &format!("--screenshot={}", shot.display()),
        ],
        &page_path,
    );
    assert!(s.status.success());
    let (w, h, rgba) = png_size(&std::fs::read(&shot).unwrap());
    assert_eq!((w, h), (1000, 1400));
    let channels = rgba.len() / (w * h) as usize;
    let inked = rgba
        .chunks(channels)
        .filter(|p| p[..3].iter().any(|&v| v < 200))
        .count();
    assert!(
        inked > 20_000,
        "the screenshot is nearly blank: {inked} dark pixels"
    );
}

#[test]
fn no_page_without_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    run(&dir, &["--no-plots"]);
    assert!(dir.join("summary.json").is_file());
    assert!(!dir.join("report.html").exists());
}

/// The records of the CSV table `path`.
fn records(path: &Path) -> Vec<csv::StringRecord> {
    csv::Reader::from_path(path)
        .unwrap()
        .records()
        .map(Result::unwrap)
        .collect()
}

/// The `href`s of the links of class `report` in `dom`.
fn report_links(dom: &str) -> Vec<String> {
    dom.split("<a class=\"report\" href=\"")
        .skip(1)
        .map(|rest| rest[..rest.find('"').unwrap()].to_string())
        .collect()
}

/// Undoes the page's percent-encoding of a link.
fn unescape(href: &str) -> String {
    let mut out = Vec::new();
    let b = href.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            out.push(u8::from_str_radix(&href[i + 1..i + 3], 16).unwrap());
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).unwrap()
}

#[test]
fn the_study_pages_name_the_files_the_studies_write() {
    use smfel::report::study_html::StudyKind;
    let files = |k: StudyKind| k.tables().iter().map(|t| t.file).collect::<Vec<_>>();
    assert_eq!(files(StudyKind::Sweep), [smfel::study::SWEEP_CSV]);
    assert_eq!(
        files(StudyKind::Compare),
        [smfel::compare::SUMMARY_CSV, smfel::compare::COMPARE_CSV]
    );
    let figures = |k: StudyKind| k.figures().iter().map(|f| f.0).collect::<Vec<_>>();
    assert_eq!(figures(StudyKind::Sweep), [smfel::study::SWEEP_HEATMAP_PNG]);
    assert_eq!(
        figures(StudyKind::Compare),
        [smfel::compare::HEATMAP_PNG, smfel::compare::ERRORS_PNG]
    );
}

#[test]
fn a_sweeps_page_loads_in_chromium_with_every_point_linked() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    let out = smfel(&[
        "sweep",
        "models/two_link.xml",
        "--param",
        "nn.alpha",
        "--values",
        "25,100",
        "--param",
        "pd.kp",
        "--values",
        "500,1000",
        "--duration",
        "1",
        "--no-baseline",
        "--plots",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let page_path = dir.join("report.html");
    let page = std::fs::read_to_string(&page_path).unwrap();
    assert_eq!(embedded_pngs(&page), 1, "the heat map");
    for needle in ["<link", "http://", "https://", "src=\"//", "<script src"] {
        assert!(!page.contains(needle), "the page holds {needle:?}");
    }
    let dom = load_page(&page_path);
    let rows = records(&dir.join("sweep.csv"));
    assert_eq!(rows.len(), 4);
    assert_eq!(dom.matches("<tr class=\"sweep-row\">").count(), rows.len());
    let links = report_links(&dom);
    assert_eq!(links.len(), 4, "one link per point, each kept its page");
    for link in &links {
        let target = dir.join(unescape(link));
        assert!(target.is_file(), "{link} -> {}", target.display());
    }
    assert!(dom.contains("<th>nn.alpha</th><td>25, 100</td>"));
    assert!(dom.contains("smfel sweep models/two_link.xml --param nn.alpha"));
}

#[test]
fn a_compare_page_loads_in_chromium_with_both_tables_and_figures() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("compare");
    let out = smfel(&[
        "compare",
        "models/two_link.xml",
        "--controllers",
        "pd,smfel",
        "--scenarios",
        "nominal",
        "--seeds",
        "1",
        "--duration",
        "1.5",
        "--cell-plots",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    let page_path = dir.join("report.html");
    let page = std::fs::read_to_string(&page_path).unwrap();
    assert_eq!(
        embedded_pngs(&page),
        2,
        "the heat map and the error envelopes"
    );
    let dom = load_page(&page_path);
    let summary = records(&dir.join("compare_summary.csv"));
    let cells = records(&dir.join("compare.csv"));
    assert_eq!(summary.len(), 2);
    assert_eq!(cells.len(), 4, "2 cells × 2 joints");
    assert_eq!(
        dom.matches("<tr class=\"summary-row\">").count(),
        summary.len()
    );
    assert_eq!(dom.matches("<tr class=\"cells-row\">").count(), cells.len());
    let links = report_links(&dom);
    assert_eq!(links.len(), cells.len(), "every cell kept its page");
    for link in &links {
        assert!(link.starts_with("cells/"), "{link}");
        assert!(dir.join(unescape(link)).is_file(), "{link}");
    }
}

/// Every file under `dir`, relative to it.
fn files_under(dir: &Path) -> std::collections::BTreeSet<std::path::PathBuf> {
    let mut out = std::collections::BTreeSet::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                todo.push(path);
            } else {
                out.insert(path.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out
}

#[test]
fn no_report_writes_no_page_and_the_same_other_files() {
    let tmp = tempfile::tempdir().unwrap();
    let (with, without) = (tmp.path().join("with"), tmp.path().join("without"));
    run(&with, &[]);
    run(&without, &["--no-report"]);
    let mut expected = files_under(&with);
    assert!(expected.remove(Path::new("report.html")));
    assert_eq!(files_under(&without), expected);
    for data in ["trajectory.csv", "fig4_tracking.png", "fig5_phase.png"] {
        assert_eq!(
            std::fs::read(with.join(data)).unwrap(),
            std::fs::read(without.join(data)).unwrap(),
            "{data}"
        );
    }

    // A sweep with every point's figures: no page anywhere, the study's table still there,
    // and the pages of the study it replaces (--force) are gone too.
    let sweep = tmp.path().join("sweep");
    let sweep_with = |extra: &[&str]| {
        let mut args = vec![
            "sweep",
            "models/two_link.xml",
            "--param",
            "nn.alpha",
            "--values",
            "25,100",
            "--duration",
            "0.5",
            "--no-baseline",
            "--plots",
            "--out",
            sweep.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let out = smfel(&args);
        assert!(out.status.success(), "{}", common::stderr(&out));
    };
    sweep_with(&[]);
    assert!(sweep.join("report.html").is_file());
    sweep_with(&["--no-report", "--force"]);
    let files = files_under(&sweep);
    assert!(files.contains(Path::new("sweep.csv")));
    assert_eq!(
        files
            .iter()
            .filter(|f| f.ends_with("fig4_tracking.png"))
            .count(),
        2
    );
    assert!(
        !files.iter().any(|f| f.ends_with("report.html")),
        "{files:?}"
    );
}
