//! Huge grids (issue 19, item 6): a sweep's points are made from their index, each checked
//! and dropped, so its memory does not grow with the grid but for its rows, and a signal is
//! answered at once at any size.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// `smfel sweep` of `nn.alpha` × `nn.hidden` (`n` × `m` points), 1 ms runs, into `out`.
fn grid(out: &Path, n: usize, m: usize, extra: &[&str]) -> Command {
    let values = |k: usize| (1..=k).map(|v| v.to_string()).collect::<Vec<_>>().join(",");
    let mut cmd = common::smfel();
    cmd.args(["sweep", "--duration", "0.001", "--no-baseline", "--out"])
        .arg(out)
        .args(["--param", "nn.alpha", "--values", &values(n)])
        .args(["--param", "nn.hidden", "--values", &values(m)])
        .args(extra);
    cmd
}

/// The child's peak resident set (kB, `VmHWM`) when it ended, read from /proc until then.
fn peak_rss_kb(mut child: std::process::Child) -> (u64, std::process::ExitStatus) {
    let status = format!("/proc/{}/status", child.id());
    let mut peak = 0;
    loop {
        if let Ok(text) = std::fs::read_to_string(&status) {
            let hwm = text
                .lines()
                .find_map(|l| l.strip_prefix("VmHWM:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok());
            peak = peak.max(hwm.unwrap_or(0));
        }
        if let Some(exit) = child.try_wait().unwrap() {
            return (peak, exit);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// A 300-point sweep peaks well under 300 MB: the points' resolved configs are not kept (on
/// the main of 2026-12-17 evening every point's config and run report were: 892 MB at 300
/// points, 2.5 GB at 1 000, out of memory at 30 000).
#[test]
fn a_sweeps_memory_does_not_hold_every_points_config() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sweep");
    let child = grid(&out, 30, 10, &[])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (peak, exit) = peak_rss_kb(child);
    assert!(exit.success(), "{exit:?}");
    let (_, rows) = common::sweep_table(&out);
    assert_eq!(rows.len(), 300);
    assert!(peak > 0, "the peak was read");
    assert!(peak < 300_000, "peak RSS {peak} kB for 300 points");
}

/// SIGINT while a 200 × 200 grid's points are checked, or a 1000 × 1000 grid's (its limit
/// lifted), is answered within a second or two: exit 130, nothing written. A 1000 × 1000
/// grid used to be listed (and its folder names made) before the first check.
#[test]
fn a_signal_while_a_huge_grid_is_checked_is_answered_at_once() {
    for (n, extra) in [
        (200, &[][..]),
        (1000, &["--max-points", "1000000", "--max-hours", "inf"][..]),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("sweep");
        let child = grid(&out, n, n, extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(700));
        common::send_signal(&child, "INT");
        let sent = Instant::now();
        let got = child.wait_with_output().unwrap();
        let took = sent.elapsed();
        assert!(
            took < Duration::from_secs(2),
            "{n} × {n}: answered in {took:?}"
        );
        assert_eq!(got.status.code(), Some(130), "{}", common::stderr(&got));
        assert!(common::stderr(&got).contains("interrupted"));
        assert!(!out.exists(), "{n} × {n}: nothing written");
    }
}
