//! `report.html`: a run's one self-contained page, loaded in a real browser (Debian's
//! headless Chromium, installed by scripts/setup.sh): no console message, no request to the
//! network, one claims row per claim of `summary.json`, every embedded figure a PNG that
//! decodes, a screenshot that is not blank.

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
    let images: Vec<&str> = page
        .split("data:image/png;base64,")
        .skip(1)
        .map(|rest| &rest[..rest.find('"').unwrap()])
        .collect();
    assert_eq!(images.len(), 2, "Fig. 4 and Fig. 5");
    for b64 in images {
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(b64)
            .unwrap();
        let (w, h, _) = png_size(&bytes);
        assert!(w > 100 && h > 100);
    }

    let dom = chromium(&["--dump-dom"], &page_path);
    assert!(dom.status.success());
    let dom_text = String::from_utf8_lossy(&dom.stdout);
    assert_eq!(
        dom_text.matches("<tr class=\"claim\">").count(),
        claims.len(),
        "one claims row per claim of summary.json"
    );
    let fails = claims.iter().filter(|c| c["pass"] == false).count();
    assert_eq!(dom_text.matches("class=\"fail\"").count(), fails);
    let log = String::from_utf8_lossy(&dom.stderr);
    assert!(
        !log.contains(":CONSOLE"),
        "console messages:\n{}",
        log.lines()
            .filter(|l| l.contains(":CONSOLE"))
            .collect::<Vec<_>>()
            .join("\n")
    );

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
