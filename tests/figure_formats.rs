//! `log.figures` (`--figures`): a run draws its figures as PNG, SVG or PDF, the page embeds
//! what it drew, a new run in another format removes the old format's files, and a build
//! without the `pdf` feature refuses "pdf" before the run, naming the key.

mod common;

use std::path::Path;

use common::run as smfel;

fn run(dir: &Path, extra: &[&str]) -> std::process::Output {
    let out_dir = dir.to_str().unwrap();
    let mut args = vec![
        "run",
        "models/two_link.xml",
        "--duration",
        "0.3",
        "--no-baseline",
        "--set",
        "log.network=true",
        "--out",
        out_dir,
        "--force",
    ];
    args.extend_from_slice(extra);
    smfel(&args)
}

#[test]
fn svg_figures_replace_the_pngs_and_the_page_embeds_them() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let out = run(&dir, &[]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    for f in ["fig4_tracking.png", "fig5_phase.png", "network.png"] {
        assert!(dir.join(f).is_file(), "{f}");
    }

    let out = run(&dir, &["--figure-format", "svg"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    for f in ["fig4_tracking", "fig5_phase", "network"] {
        let svg = std::fs::read_to_string(dir.join(format!("{f}.svg"))).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("</svg>"), "{f}.svg");
        assert!(
            !dir.join(format!("{f}.png")).exists(),
            "the PNG run's {f}.png was left"
        );
    }
    // Fig. 4 says what it draws: its title and one panel per joint and quantity.
    let fig4 = std::fs::read_to_string(dir.join("fig4_tracking.svg")).unwrap();
    assert!(fig4.contains("Tracking (Fig. 4)"), "title missing");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["config"]["log"]["figures"], "svg");
    let written: Vec<&str> = summary["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["state"] == "written")
        .map(|o| o["file"].as_str().unwrap())
        .collect();
    assert!(written.contains(&"fig4_tracking.svg"), "{written:?}");
    assert!(!written.iter().any(|f| f.ends_with(".png")), "{written:?}");
    let page = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert_eq!(page.matches("data:image/svg+xml;base64,").count(), 3);
    assert!(!page.contains("data:image/png"));
}

#[test]
#[cfg(not(feature = "pdf"))]
fn pdf_without_the_feature_is_refused_before_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let out = run(&dir, &["--figures", "pdf"]);
    common::assert_clean_error(&out, 2, &["log.figures", "--features pdf"]);
    assert!(!dir.join("summary.json").exists());
}

#[test]
#[cfg(feature = "pdf")]
fn pdf_figures_are_pdfs_and_the_page_links_them() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let out = run(&dir, &["--figures", "pdf"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
    for f in ["fig4_tracking.pdf", "fig5_phase.pdf", "network.pdf"] {
        let bytes = std::fs::read(dir.join(f)).unwrap();
        assert!(bytes.starts_with(b"%PDF-"), "{f}");
    }
    let page = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(page.contains("<a href=\"fig4_tracking.pdf\">"));
}

#[test]
fn an_unknown_format_names_the_key_and_the_formats() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run(&tmp.path().join("run"), &["--figures", "jpeg"]);
    common::assert_clean_error(&out, 2, &["log.figures", "png"]);
}
