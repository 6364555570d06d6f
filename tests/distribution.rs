//! What a package of smfel ships beside the binary (issue 22, item 7): the version line names
//! the MuJoCo library, shell completions and man pages are generated from the command line
//! itself, and the licence files match Cargo.toml.

use std::path::Path;

mod common;
use common::run as smfel;

fn commands() -> Vec<&'static str> {
    let mut all = vec!["run", "check", "sweep", "config", "compare", "bench"];
    if cfg!(feature = "render") {
        all.push("render");
    }
    all.extend(["completions", "man"]);
    all
}

#[test]
fn the_version_names_the_mujoco_library_it_runs_on() {
    let out = smfel(&["--version"]);
    assert!(out.status.success());
    let v = smfel::mujoco::version();
    let expected = format!(
        "smfel {} (MuJoCo {}.{}.{})\n",
        env!("CARGO_PKG_VERSION"),
        v / 100,
        v / 10 % 10,
        v % 10
    );
    assert_eq!(String::from_utf8_lossy(&out.stdout), expected);
    assert_eq!(v, 222, "Debian's libmujoco 2.2.2");
}

#[test]
fn completions_know_every_command_and_flag() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let out = smfel(&["completions", shell]);
        assert!(out.status.success(), "{shell}");
        let text = String::from_utf8_lossy(&out.stdout);
        for cmd in commands() {
            assert!(text.contains(cmd), "{shell}: no {cmd}");
        }
        assert!(text.contains("max-hours"), "{shell}: a sweep flag");
    }
    let bad = smfel(&["completions", "tcsh"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("tcsh"));
}

#[test]
fn man_pages_are_written_per_command() {
    let dir = tempfile::tempdir().unwrap();
    let out = smfel(&["man", dir.path().to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let main = std::fs::read_to_string(dir.path().join("smfel.1")).unwrap();
    assert!(main.starts_with(".ie"), "roff");
    assert!(
        main.contains(".TH smfel 1"),
        "{}",
        &main[..200.min(main.len())]
    );
    for cmd in commands() {
        let page = std::fs::read_to_string(dir.path().join(format!("smfel-{cmd}.1"))).unwrap();
        assert!(page.contains(&format!(".TH smfel-{cmd} 1")), "{cmd}");
        assert!(page.contains(&format!("smfel {cmd}")), "{cmd}: synopsis");
    }
    let listed = String::from_utf8_lossy(&out.stdout);
    assert_eq!(listed.lines().count(), commands().len() + 1);
    // A folder that cannot be made: one line on stderr and a failure.
    let file = dir.path().join("smfel.1");
    let bad = smfel(&["man", file.join("sub").to_str().unwrap()]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn the_licence_files_match_cargo_toml() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
    assert!(manifest.contains("license = \"MIT OR Apache-2.0\""));
    let mit = std::fs::read_to_string(root.join("LICENSE-MIT")).unwrap();
    assert!(mit.contains("Permission is hereby granted, free of charge"));
    let apache = std::fs::read_to_string(root.join("LICENSE-APACHE")).unwrap();
    assert!(apache.contains("Apache License") && apache.contains("Version 2.0, January 2004"));
    let cff = std::fs::read_to_string(root.join("CITATION.cff")).unwrap();
    assert!(cff.contains(&format!("version: {}", env!("CARGO_PKG_VERSION"))));
}
