//! Every output of every shipped config and command, byte for byte: short runs of each preset,
//! controller, scenario and study, each output file's SHA-256 against
//! `tests/golden/outputs.sha256`. Restructuring the code must not change a single byte of what
//! a run writes; a change that means to (a new column, a fixed bug) re-blesses the manifest with
//! `SMFEL_BLESS_GOLDEN=1 cargo test --release --test golden_outputs` and says why in its commit.
//!
//! Text outputs (HTML pages too) have the temporary output folder replaced by `<OUT>` before hashing, so that
//! the manifest does not depend on where the test runs.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use rayon::prelude::*;
use sha2::{Digest, Sha256};

const MANIFEST: &str = "tests/golden/outputs.sha256";

/// (case name, arguments after `smfel`; `OUT` stands for the case's output folder).
const CASES: &[(&str, &[&str])] = &[
    (
        "default",
        &["run", "models/two_link.xml", "--duration", "1.5"],
    ),
    (
        "paper",
        &["run", "--config", "configs/paper.toml", "--duration", "1.5"],
    ),
    (
        "paper_wide",
        &[
            "run",
            "--config",
            "configs/paper_wide.toml",
            "--duration",
            "1.5",
        ],
    ),
    (
        "robust",
        &[
            "run",
            "--config",
            "configs/robust.toml",
            "--duration",
            "1.5",
        ],
    ),
    (
        "three_link",
        &["run", "models/three_link.xml", "--duration", "1.2"],
    ),
    (
        "puma560",
        &["run", "models/puma560.xml", "--duration", "1.2"],
    ),
    (
        "analytic",
        &[
            "run",
            "--plant",
            "analytic",
            "--duration",
            "1.2",
            "--no-baseline",
        ],
    ),
    (
        "pd",
        &["run", "--set", "sim.controller=pd", "--duration", "1.2"],
    ),
    (
        "computed_torque",
        &[
            "run",
            "--set",
            "sim.controller=computed_torque",
            "--set",
            "computed_torque.mass_scale=[0.8, 1.2]",
            "--duration",
            "1.2",
        ],
    ),
    (
        "integrator",
        &[
            "run",
            "--set",
            "sim.controller=integrator",
            "--duration",
            "1.2",
        ],
    ),
    (
        "pid",
        &["run", "--set", "sim.controller=pid", "--duration", "1.2"],
    ),
    (
        "smc",
        &["run", "--set", "sim.controller=smc", "--duration", "1.2"],
    ),
    (
        "fel_gradient",
        &[
            "run",
            "--set",
            "sim.controller=fel_gradient",
            "--set",
            "nn.freeze_after_s=1.0",
            "--duration",
            "1.2",
        ],
    ),
    (
        "logs",
        &[
            "run",
            "--set",
            "log.network=true",
            "--set",
            "log.seconds=true",
            "--log-every",
            "7",
            "--duration",
            "2.0",
        ],
    ),
    (
        "compare",
        &[
            "compare",
            "--seeds",
            "1",
            "--controllers",
            "pd,smfel,computed_torque",
            "--duration",
            "1.2",
        ],
    ),
    (
        "sweep",
        &[
            "sweep",
            "--param",
            "nn.alpha",
            "--values",
            "100,300",
            "--param",
            "nn.delta",
            "--values",
            "0.05,0.1",
            "--plots",
            "--duration",
            "1.2",
        ],
    ),
];

fn sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Every file under `dir`, by its path relative to `dir` (with `/`), hashed.
fn hash_tree(root: &Path, dir: &Path, out: &mut BTreeMap<String, String>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            hash_tree(root, &path, out);
            continue;
        }
        let rel = path
            .strip_prefix(root)
            .unwrap()
            .to_string_lossy()
            .into_owned();
        let bytes = std::fs::read(&path).unwrap();
        let text_like = [".csv", ".json", ".md", ".txt", ".html"]
            .iter()
            .any(|ext| rel.ends_with(ext));
        let bytes = if text_like {
            let root_text = root.to_string_lossy();
            String::from_utf8(bytes)
                .unwrap()
                .replace(root_text.as_ref(), "<OUT>")
                .into_bytes()
        } else {
            bytes
        };
        out.insert(rel, sha256(&bytes));
    }
}

fn run_case(name: &str, args: &[&str], tmp: &Path) -> BTreeMap<String, String> {
    let out = tmp.join(name);
    let mut full: Vec<&str> = args.to_vec();
    let out_s = out.to_str().unwrap();
    full.extend(["--out", out_s]);
    let result = common::run(&full);
    assert_eq!(
        result.status.code(),
        Some(0),
        "{name}: {}",
        common::stderr(&result)
    );
    let mut hashes = BTreeMap::new();
    hash_tree(&out, &out, &mut hashes);
    hashes
        .into_iter()
        .map(|(k, v)| (format!("{name}/{k}"), v))
        .collect()
}

#[test]
fn every_output_of_every_shipped_config_is_byte_identical_to_the_manifest() {
    let tmp = tempfile::tempdir().unwrap();
    let got: BTreeMap<String, String> = CASES
        .par_iter()
        .map(|(name, args)| run_case(name, args, tmp.path()))
        .reduce(BTreeMap::new, |mut a, b| {
            a.extend(b);
            a
        });
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join(MANIFEST);
    if std::env::var_os("SMFEL_BLESS_GOLDEN").is_some() {
        let text: String = got.iter().map(|(k, v)| format!("{v}  {k}\n")).collect();
        std::fs::write(&manifest, text).unwrap();
        return;
    }
    let want: BTreeMap<String, String> = std::fs::read_to_string(&manifest)
        .expect("tests/golden/outputs.sha256 (bless it with SMFEL_BLESS_GOLDEN=1)")
        .lines()
        .map(|l| {
            let (hash, path) = l.split_once("  ").unwrap();
            (path.to_string(), hash.to_string())
        })
        .collect();
    let missing: Vec<_> = want.keys().filter(|k| !got.contains_key(*k)).collect();
    let extra: Vec<_> = got.keys().filter(|k| !want.contains_key(*k)).collect();
    let changed: Vec<_> = want
        .iter()
        .filter(|(k, v)| got.get(*k).is_some_and(|g| g != *v))
        .map(|(k, _)| k)
        .collect();
    assert!(
        missing.is_empty() && extra.is_empty() && changed.is_empty(),
        "outputs differ from {MANIFEST}:\n  changed: {changed:?}\n  missing: {missing:?}\n  new: {extra:?}"
    );
}
