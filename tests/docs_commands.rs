//! Every command of the docs runs as pasted, in order, from a fresh copy of the repository.
//!
//! The convention (docs/house.md, "The docs' commands"): a fenced ```` ```sh ```` block of
//! README.md or docs/*.md holds commands a reader pastes, in the order of the pages (README.md,
//! then docs/*.md by name) and of the blocks within a page; ```` ```text ```` blocks are
//! outputs and synopses. This test copies the tracked files (`git ls-files`, as they are on
//! disk) into a temporary folder, then runs each `sh` block there with bash (`set -e`), one
//! after the other, with
//!
//! - `SMFEL_DURATION` set (default 1 s; `SMFEL_DOCS_DURATION` changes it): the binary's
//!   `--duration` when a command gives none, so the studies stay short;
//! - `smfel`, `cargo run --release [...] -- ARGS` and the scripts' `cargo build --release` and
//!   `target/release/smfel` mapped to the binary this test was built with: nothing rebuilds;
//! - `scripts/setup.sh` a no-op that says so: scripts/test.sh ran it before the tests;
//! - `.venv` linked to the repository's, for the Python commands. Without a `.venv` (built by
//!   scripts/setup.sh) the test fails and says so, unless `SMFEL_DOCS_SKIP_PYTHON=1`, which
//!   skips the blocks that call `.venv/` and lists them.
//!
//! A block that cannot run here is preceded by `<!-- docs-test: skip — REASON -->`; a skip
//! without a reason, or one not followed by an `sh` block, fails the test, and every skip is
//! listed on stderr. A failing block fails the test naming its file, line and command.
//!
//! Run alone: `cargo test --release --test docs_commands -- --nocapture`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// One fenced `sh` block of a page.
#[derive(Debug, Clone)]
struct Block {
    /// The page, relative to the repository.
    file: String,
    /// The 1-based line of the block's first command (the line after the fence).
    line: usize,
    /// The commands, as written.
    text: String,
    /// `Some(reason)` when the block is annotated as skipped.
    skip: Option<String>,
}

const SKIP_MARK: &str = "<!-- docs-test: skip";

/// The `sh` blocks of `text` (the page `file`), in order; `Err` names a malformed annotation.
fn blocks(file: &str, text: &str) -> Result<Vec<Block>, String> {
    let mut out = Vec::new();
    let mut pending_skip: Option<(usize, String)> = None;
    // (info, first line, body, the fence's indentation, which CommonMark strips from the body)
    let mut fence: Option<(String, usize, String, usize)> = None;
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        if let Some((info, first, body, indent)) = &mut fence {
            if line.trim_start().starts_with("```") && line.trim() == "```" {
                if info == "sh" {
                    out.push(Block {
                        file: file.to_string(),
                        line: *first,
                        text: std::mem::take(body),
                        skip: pending_skip.take().map(|(_, r)| r),
                    });
                } else if let Some((at, _)) = pending_skip.take() {
                    return Err(format!(
                        "{file}:{at}: a docs-test skip must come right before a ```sh block, \
                         not a ```{info} one"
                    ));
                }
                fence = None;
            } else {
                let spaces = line.len() - line.trim_start_matches(' ').len();
                body.push_str(&line[spaces.min(*indent)..]);
                body.push('\n');
            }
            continue;
        }
        let trimmed = line.trim();
        if let Some(info) = trimmed.strip_prefix("```") {
            let indent = line.len() - line.trim_start_matches(' ').len();
            fence = Some((info.trim().to_string(), n + 1, String::new(), indent));
            continue;
        }
        if let Some(rest) = trimmed.strip_prefix(SKIP_MARK) {
            if let Some((at, _)) = pending_skip {
                return Err(format!(
                    "{file}:{at}: a docs-test skip without its ```sh block"
                ));
            }
            let reason = rest
                .trim_end_matches("-->")
                .trim()
                .trim_start_matches(['—', '-', ':'])
                .trim();
            if reason.is_empty() || !rest.trim_end().ends_with("-->") {
                return Err(format!(
                    "{file}:{n}: a docs-test skip needs a reason: `{SKIP_MARK} — why -->`"
                ));
            }
            pending_skip = Some((n, reason.to_string()));
            continue;
        }
        if !trimmed.is_empty() && pending_skip.is_some() {
            let (at, _) = pending_skip.take().unwrap_or_default();
            return Err(format!(
                "{file}:{at}: a docs-test skip must come right before a ```sh block"
            ));
        }
    }
    if let Some((at, _)) = pending_skip {
        return Err(format!(
            "{file}:{at}: a docs-test skip without its ```sh block"
        ));
    }
    if let Some((_, first, _, _)) = fence {
        return Err(format!(
            "{file}:{}: a fence that is never closed",
            first - 1
        ));
    }
    Ok(out)
}

/// README.md, then docs/*.md by name: the order a reader of the whole set pastes in.
fn pages(root: &Path) -> Vec<String> {
    let mut docs: Vec<String> = std::fs::read_dir(root.join("docs"))
        .expect("docs/ is readable")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".md"))
        .map(|n| format!("docs/{n}"))
        .collect();
    docs.sort();
    std::iter::once("README.md".to_string())
        .chain(docs)
        .collect()
}

/// Copies the files `git ls-files` lists (as they are on disk; deleted ones left out) from
/// `root` into `dest`.
fn copy_tracked(root: &Path, dest: &Path) {
    let listed = Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(root)
        .output()
        .expect("git runs");
    assert!(
        listed.status.success(),
        "git ls-files failed in {}",
        root.display()
    );
    for name in listed.stdout.split(|b| *b == 0).filter(|n| !n.is_empty()) {
        let rel = Path::new(std::str::from_utf8(name).expect("UTF-8 file names"));
        let from = root.join(rel);
        if !from.is_file() {
            continue;
        }
        let to = dest.join(rel);
        std::fs::create_dir_all(to.parent().expect("a parent")).expect("mkdir");
        std::fs::copy(&from, &to).unwrap_or_else(|e| panic!("copy {}: {e}", from.display()));
    }
}

/// The folder of shims put first on the PATH: `smfel` and `cargo`.
fn shims(dir: &Path, binary: &Path) {
    std::fs::create_dir_all(dir).expect("mkdir shims");
    std::os::unix::fs::symlink(binary, dir.join("smfel")).expect("symlink smfel");
    let cargo = format!(
        r#"#!/usr/bin/env bash
# docs test: cargo mapped to the binary the test was built with ({bin})
case "${{1:-}}" in
  run)
    case " $* " in
      *" --example "*|*" --bin "*|*" -p "*|*" --package "*|*" --manifest-path "*)
        echo "docs test: \`cargo $*\` runs another program than smfel, which the test does not build; mark the block <!-- docs-test: skip — why -->" >&2
        exit 127 ;;
    esac
    while [ $# -gt 0 ] && [ "$1" != "--" ]; do shift; done
    [ $# -gt 0 ] && shift
    exec smfel "$@" ;;
  build) exit 0 ;;
esac
echo "docs test: \`cargo $*\` is not mapped (only \`cargo run ... -- ARGS\` and \`cargo build\`); mark the block <!-- docs-test: skip — why -->" >&2
exit 127
"#,
        bin = binary.display()
    );
    let path = dir.join("cargo");
    std::fs::write(&path, cargo).expect("write cargo shim");
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).expect("chmod");
}

/// How a run of the blocks went.
#[derive(Debug, Default)]
struct Outcome {
    ran: Vec<(Block, f64)>,
    skipped: Vec<Block>,
    /// The first failure, as the message the test prints.
    failure: Option<String>,
}

/// Runs `blocks` in `copy`, in order, until one fails.
fn run_blocks(copy: &Path, shim_dir: &Path, duration: &str, blocks: &[Block]) -> Outcome {
    let path = format!(
        "{}:{}",
        shim_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut outcome = Outcome::default();
    let skip_python = std::env::var_os("SMFEL_DOCS_SKIP_PYTHON").is_some_and(|v| v == "1");
    for block in blocks {
        if block.skip.is_some() {
            outcome.skipped.push(block.clone());
            continue;
        }
        if block.text.contains(".venv/") && !copy.join(".venv").exists() {
            if skip_python {
                let mut b = block.clone();
                b.skip = Some("SMFEL_DOCS_SKIP_PYTHON=1 and no .venv".into());
                outcome.skipped.push(b);
                continue;
            }
            outcome.failure = Some(format!(
                "{}:{}: this block calls .venv/, and the repository has no .venv: run \
                 scripts/setup.sh first (it builds .venv and the Python package), or set \
                 SMFEL_DOCS_SKIP_PYTHON=1 to skip the Python blocks",
                block.file, block.line
            ));
            return outcome;
        }
        // Line 1 of the script is the ERR trap; the block's lines follow from line 3.
        let script = format!(
            "trap 'echo \"docs-test: line $LINENO: $BASH_COMMAND\" >&2' ERR\nset -eE -o pipefail\n{}",
            block.text
        );
        let start = Instant::now();
        let out = Command::new("timeout")
            .args(["--kill-after=10", "600", "bash", "-c", &script])
            .current_dir(copy)
            .env("PATH", &path)
            .env("SMFEL_DURATION", duration)
            .env_remove("RUST_BACKTRACE")
            .stdin(Stdio::null())
            .output()
            .expect("bash runs");
        let secs = start.elapsed().as_secs_f64();
        if out.status.success() {
            outcome.ran.push((block.clone(), secs));
            continue;
        }
        let stderr = String::from_utf8_lossy(&out.stderr);
        let stdout = String::from_utf8_lossy(&out.stdout);
        // The trap's line, mapped back to the page.
        let (line, command) = stderr
            .lines()
            .rev()
            .find_map(|l| {
                let rest = l.strip_prefix("docs-test: line ")?;
                let (n, cmd) = rest.split_once(": ")?;
                Some((n.parse::<usize>().ok()?, cmd.to_string()))
            })
            .map(|(n, cmd)| (block.line + n.saturating_sub(3), cmd))
            .unwrap_or((block.line, block.text.lines().next().unwrap_or("").into()));
        let tail = |s: &str| {
            let lines: Vec<&str> = s.lines().collect();
            lines[lines.len().saturating_sub(15)..].join("\n")
        };
        let mut msg = format!(
            "{}:{line}: `{command}` failed ({}) in the block at {}:{} (run in {}, SMFEL_DURATION={duration})\n",
            block.file,
            out.status,
            block.file,
            block.line,
            copy.display()
        );
        let _ = write!(
            msg,
            "--- stderr (last lines)\n{}\n--- stdout (last lines)\n{}",
            tail(&stderr),
            tail(&stdout)
        );
        outcome.failure = Some(msg);
        return outcome;
    }
    outcome
}

#[test]
fn every_sh_block_of_the_docs_runs_in_order_from_a_fresh_copy() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut all = Vec::new();
    for page in pages(root) {
        let text = std::fs::read_to_string(root.join(&page)).expect("page readable");
        match blocks(&page, &text) {
            Ok(b) => all.extend(b),
            Err(e) => panic!("{e}"),
        }
    }
    let tmp = tempfile::Builder::new()
        .prefix("smfel-docs-")
        .tempdir()
        .expect("temp dir");
    let copy = tmp.path().join("smfel");
    copy_tracked(root, &copy);
    let binary = PathBuf::from(env!("CARGO_BIN_EXE_smfel"));
    // The scripts call target/release/smfel after their (mapped) cargo build.
    std::fs::create_dir_all(copy.join("target/release")).expect("mkdir target");
    std::os::unix::fs::symlink(&binary, copy.join("target/release/smfel")).expect("symlink");
    if root.join(".venv").exists() {
        std::os::unix::fs::symlink(root.join(".venv"), copy.join(".venv")).expect("link .venv");
    }
    // scripts/setup.sh installs system packages and rebuilds .venv's extension: done before the
    // tests (scripts/test.sh runs it first), so in the copy it says so and does nothing.
    std::fs::write(
        copy.join("scripts/setup.sh"),
        "#!/usr/bin/env bash\necho 'docs test: scripts/setup.sh mapped to a no-op (scripts/test.sh ran it before the tests)' >&2\n",
    )
    .expect("write the setup.sh shim");
    let shim_dir = tmp.path().join("bin");
    shims(&shim_dir, &binary);
    let duration = std::env::var("SMFEL_DOCS_DURATION").unwrap_or_else(|_| "1".into());

    let start = Instant::now();
    let outcome = run_blocks(&copy, &shim_dir, &duration, &all);
    let mut report = format!(
        "docs commands: {} blocks ran, {} skipped, in {:.1} s (SMFEL_DURATION={duration})\n",
        outcome.ran.len(),
        outcome.skipped.len(),
        start.elapsed().as_secs_f64()
    );
    for (b, secs) in &outcome.ran {
        let _ = writeln!(report, "  ran     {}:{} ({secs:.1} s)", b.file, b.line);
    }
    for b in &outcome.skipped {
        let _ = writeln!(
            report,
            "  skipped {}:{}: {}",
            b.file,
            b.line,
            b.skip.as_deref().unwrap_or("")
        );
    }
    eprint!("{report}");
    if let Some(failure) = outcome.failure {
        // Keep the copy for a look.
        let kept = tmp.keep();
        panic!("{failure}\n(the copy is kept in {})", kept.display());
    }
    assert!(
        outcome.ran.len() >= 10,
        "only {} blocks ran: has the convention changed?\n{report}",
        outcome.ran.len()
    );
}

/// The runner itself: a failing command is named by page, line and command; a skip needs a
/// reason and an `sh` block after it.
#[test]
fn a_failing_block_names_its_page_line_and_command() {
    let page = "Intro\n\n```sh\ntrue\n```\n\n```text\n$ false\n```\n\n```sh\necho one\nls no-such-file-here\necho never\n```\n";
    let found = blocks("docs/x.md", page).expect("parses");
    assert_eq!(found.len(), 2);
    assert_eq!((found[0].line, found[1].line), (4, 12));
    let tmp = tempfile::tempdir().expect("temp dir");
    let shim_dir = tmp.path().join("bin");
    shims(&shim_dir, Path::new(env!("CARGO_BIN_EXE_smfel")));
    let outcome = run_blocks(tmp.path(), &shim_dir, "1", &found);
    assert_eq!(outcome.ran.len(), 1);
    let failure = outcome.failure.expect("the second block fails");
    assert!(
        failure.starts_with("docs/x.md:13: `ls no-such-file-here` failed"),
        "{failure}"
    );
    // The mapped commands: `cargo run --release -- ARGS` is the binary, `cargo install` is not.
    let mapped = blocks(
        "docs/y.md",
        "```sh\ncargo run --release -- --version | grep -q MuJoCo\nsmfel --version\ncargo install --path .\n```\n```sh\ncargo run --release --example paper -- x\n```\n",
    )
    .expect("parses");
    let failure = run_blocks(tmp.path(), &shim_dir, "1", &mapped)
        .failure
        .expect("cargo install is not mapped");
    assert!(
        failure.starts_with("docs/y.md:4: `cargo install --path .` failed"),
        "{failure}"
    );
    let failure = run_blocks(tmp.path(), &shim_dir, "1", &mapped[1..])
        .failure
        .expect("an example is not the binary");
    assert!(
        failure.starts_with("docs/y.md:7: `cargo run --release --example paper -- x` failed"),
        "{failure}"
    );

    for (bad, why) in [
        (
            "<!-- docs-test: skip -->\n```sh\ntrue\n```\n",
            "needs a reason",
        ),
        (
            "<!-- docs-test: skip — slow -->\n```text\nx\n```\n",
            "not a ```text",
        ),
        (
            "<!-- docs-test: skip — slow -->\nprose\n```sh\ntrue\n```\n",
            "right before",
        ),
        ("```sh\ntrue\n", "never closed"),
    ] {
        let e = blocks("docs/z.md", bad).expect_err(bad);
        assert!(e.starts_with("docs/z.md:") && e.contains(why), "{bad}: {e}");
    }
    let nested = blocks(
        "docs/n.md",
        "1. Step\n\n   ```sh\n   cat > f <<'EOF'\n     x\n   EOF\n   ```\n",
    )
    .expect("parses");
    assert_eq!(nested[0].text, "cat > f <<'EOF'\n  x\nEOF\n");
    let ok = blocks(
        "docs/z.md",
        "<!-- docs-test: skip — takes an hour -->\n```sh\nsleep 3600\n```\n",
    )
    .expect("parses");
    assert_eq!(ok[0].skip.as_deref(), Some("takes an hour"));
}

/// `SMFEL_DURATION` stands for `--duration` where none is given: applied, noted on stderr,
/// recorded in `summary.json`; the flag wins; phases and bad values are refused naming it.
#[test]
fn smfel_duration_stands_for_a_missing_duration_flag() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().expect("temp dir");
    let smfel = |env: &str, args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_smfel"))
            .args(args)
            .current_dir(root)
            .env("SMFEL_DURATION", env)
            .output()
            .expect("smfel runs")
    };
    let duration = |dir: &Path| -> f64 {
        let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
        let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
        v["config"]["sim"]["duration_s"]
            .as_f64()
            .expect("duration_s")
    };
    let a = tmp.path().join("a");
    let out = smfel(
        "0.25",
        &[
            "run",
            "--no-baseline",
            "--no-plots",
            "--out",
            a.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("note: SMFEL_DURATION=0.25: --duration 0.25"),
        "{stderr}"
    );
    assert_eq!(duration(&a), 0.25);
    let b = tmp.path().join("b");
    let out = smfel(
        "0.25",
        &[
            "run",
            "--no-baseline",
            "--no-plots",
            "--duration",
            "0.5",
            "--out",
            b.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{out:?}");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("SMFEL_DURATION"));
    assert_eq!(duration(&b), 0.5);
    // A --set of the duration is the command line too.
    let e = tmp.path().join("e");
    let out = smfel(
        "0.25",
        &[
            "run",
            "--no-baseline",
            "--no-plots",
            "--set",
            "sim.duration_s=0.5",
            "--out",
            e.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{out:?}");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("SMFEL_DURATION"));
    assert_eq!(duration(&e), 0.5);
    // Empty is unset: the preset's 4 s.
    let c = tmp.path().join("c");
    let out = smfel(
        "",
        &[
            "run",
            "--no-baseline",
            "--no-plots",
            "--out",
            c.to_str().unwrap(),
        ],
    );
    assert!(out.status.success(), "{out:?}");
    assert_eq!(duration(&c), 4.0);
    for (env, args, says) in [
        (
            "abc",
            vec!["run"],
            "SMFEL_DURATION=\"abc\": not a number of seconds",
        ),
        (
            "2",
            vec!["run", "--config", "configs/model_learning_two_link.toml"],
            "the phases last 280 s",
        ),
        (
            "-1",
            vec!["sweep", "--param", "nn.alpha", "--values", "25"],
            "the duration came from SMFEL_DURATION=-1",
        ),
        (
            "-1",
            vec!["compare"],
            "the duration came from SMFEL_DURATION=-1",
        ),
        (
            "0",
            vec!["bench"],
            "the duration came from SMFEL_DURATION=0",
        ),
    ] {
        let mut args = args.clone();
        let d = tmp
            .path()
            .join(format!("refused_{}_{}", args[0], env.len()));
        args.extend(["--out", d.to_str().unwrap()]);
        let out = smfel(env, &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(says), "{args:?}: {stderr}");
        assert!(stderr.contains("SMFEL_DURATION"), "{args:?}: {stderr}");
    }
}
