//! The house rule of `src/lib.rs`: data flows one way down the module list, no module imports
//! one listed after it (so the import graph has no cycle). Read from the sources: every
//! `crate::MODULE` path outside comments and test modules is an import arrow.

use std::collections::BTreeSet;
use std::path::Path;

/// The order of `src/lib.rs`'s module list (checked against its text below).
const ORDER: &[&str] = &[
    "mujoco",
    "robot",
    "param",
    "nonfinite",
    "dynamics",
    "plant",
    "scenario",
    "control",
    "trajectory",
    "sim",
    "log",
    "config",
    "report",
    "output",
    "plot",
    "video",
    "experiment",
    "study",
    "bench",
    "cli",
];

/// `crate::X` paths of one source file, without comments and `#[cfg(test)]` modules.
fn imports(text: &str) -> BTreeSet<String> {
    let code = text.split("#[cfg(test)]").next().unwrap_or("");
    let mut found = BTreeSet::new();
    for line in code.lines() {
        let line = line.split("//").next().unwrap_or("");
        let mut rest = line;
        while let Some(at) = rest.find("crate::") {
            rest = &rest[at + "crate::".len()..];
            // `crate::{a, b::c}` names several modules at once.
            let names: Vec<&str> = match rest.strip_prefix('{') {
                Some(group) => group
                    .split('}')
                    .next()
                    .unwrap_or("")
                    .split(',')
                    .map(str::trim)
                    .collect(),
                None => vec![rest],
            };
            for name in names {
                let name: String = name
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if !name.is_empty() {
                    found.insert(name);
                }
            }
        }
    }
    found
}

fn walk(dir: &Path, files: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            walk(&path, files);
        } else if path.extension().is_some_and(|e| e == "rs") {
            files.push(path);
        }
    }
}

#[test]
fn no_module_imports_one_listed_after_it() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    walk(&src, &mut files);
    let mut wrong = Vec::new();
    let mut modules = BTreeSet::new();
    for file in &files {
        let rel = file.strip_prefix(&src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        let module = first.trim_end_matches(".rs").to_string();
        if module == "lib" || module == "main" {
            continue;
        }
        modules.insert(module.clone());
        let Some(rank) = ORDER.iter().position(|m| *m == module) else {
            wrong.push(format!(
                "{}: module `{module}` is not in the list",
                rel.display()
            ));
            continue;
        };
        for target in imports(&std::fs::read_to_string(file).unwrap()) {
            if target == module {
                continue;
            }
            match ORDER.iter().position(|m| *m == target) {
                Some(t) if t > rank => wrong.push(format!(
                    "{}: `{module}` imports `{target}`, listed after it",
                    rel.display()
                )),
                _ => {}
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    // The same order as the crate docs' module list (`src/lib.rs`), which users read.
    let lib = std::fs::read_to_string(src.join("lib.rs")).unwrap();
    let at: Vec<usize> = ORDER
        .iter()
        .map(|m| {
            lib.find(&format!("[`{m}`]"))
                .or_else(|| lib.find(&format!("* `{m}`")))
                .unwrap_or_else(|| panic!("src/lib.rs does not list `{m}`"))
        })
        .collect();
    for (k, pair) in at.windows(2).enumerate() {
        assert!(
            pair[0] < pair[1],
            "src/lib.rs lists `{}` before `{}`",
            ORDER[k + 1],
            ORDER[k]
        );
    }
    // The list names what exists: a module removed from src/ leaves the list too.
    for m in ORDER {
        assert!(modules.contains(*m), "`{m}` is listed but not in src/");
    }
}

#[test]
fn the_import_reader_sees_an_arrow_and_skips_comments_and_tests() {
    let text = "use crate::config::Config;\nuse crate::{sim::Step, study};\n// crate::plot in a comment\nfn f() { crate::log::x() }\n#[cfg(test)]\nmod tests { use crate::cli; }\n";
    let found: Vec<String> = imports(text).into_iter().collect();
    assert_eq!(found, ["config", "log", "sim", "study"]);
}
