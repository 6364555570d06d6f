//! Finds the system MuJoCo 2.2 and generates its FFI bindings with bindgen.
//!
//! Discovery order, first hit wins:
//! 1. `MUJOCO_INCLUDE_DIR` (the folder that holds `mujoco/mujoco.h`, or `mujoco.h` itself) and
//!    `MUJOCO_LIB_DIR` (the folder that holds `libmujoco.so`);
//! 2. the Debian locations of `libmujoco-dev`: `/usr/include` and the multiarch lib folder.
//!
//! Debian ships no pkg-config file for MuJoCo, so there is no pkg-config step.

use std::env;
use std::path::{Path, PathBuf};

const HELP: &str = "install the Debian packages `libmujoco-dev` (MuJoCo 2.2.2) and `libclang-dev` \
(for bindgen), e.g. with `scripts/setup.sh`, or point MUJOCO_INCLUDE_DIR at the folder holding \
mujoco/mujoco.h and MUJOCO_LIB_DIR at the folder holding libmujoco.so";

fn include_dir() -> PathBuf {
    let candidates: Vec<PathBuf> = match env::var_os("MUJOCO_INCLUDE_DIR") {
        Some(dir) => {
            let dir = PathBuf::from(dir);
            // Accept both `/usr/include` and `/usr/include/mujoco`.
            vec![
                dir.clone(),
                dir.parent().map(Path::to_path_buf).unwrap_or(dir),
            ]
        }
        None => vec![
            PathBuf::from("/usr/include"),
            PathBuf::from("/usr/local/include"),
        ],
    };
    candidates
        .into_iter()
        .find(|d| d.join("mujoco/mujoco.h").is_file())
        .unwrap_or_else(|| {
            let tried = match env::var("MUJOCO_INCLUDE_DIR") {
                Ok(dir) => format!("MUJOCO_INCLUDE_DIR={dir}"),
                Err(_) => "/usr/include and /usr/local/include".into(),
            };
            panic!("smfel: MuJoCo header mujoco/mujoco.h not found (looked in {tried}); {HELP}")
        })
}

fn lib_dir() -> Option<PathBuf> {
    if let Some(dir) = env::var_os("MUJOCO_LIB_DIR") {
        let dir = PathBuf::from(dir);
        if !dir.join("libmujoco.so").exists() {
            panic!(
                "smfel: MUJOCO_LIB_DIR={} holds no libmujoco.so; {HELP}",
                dir.display()
            );
        }
        return Some(dir);
    }
    let arch = env::var("CARGO_CFG_TARGET_ARCH").unwrap_or_default();
    let os = env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let multiarch = format!("/usr/lib/{arch}-{os}-gnu");
    [multiarch.as_str(), "/usr/lib", "/usr/local/lib"]
        .iter()
        .map(PathBuf::from)
        .find(|d| d.join("libmujoco.so").exists())
}

fn main() {
    println!("cargo:rerun-if-env-changed=MUJOCO_INCLUDE_DIR");
    println!("cargo:rerun-if-env-changed=MUJOCO_LIB_DIR");
    println!("cargo:rerun-if-changed=build.rs");

    let include = include_dir();
    let header = include.join("mujoco/mujoco.h");
    println!("cargo:rerun-if-changed={}", header.display());

    match lib_dir() {
        Some(dir) => println!("cargo:rustc-link-search=native={}", dir.display()),
        None => panic!("smfel: libmujoco.so not found; {HELP}"),
    }
    println!("cargo:rustc-link-lib=dylib=mujoco");

    let bindings = bindgen::Builder::default()
        .header(header.to_string_lossy())
        .clang_arg(format!("-I{}", include.display()))
        .allowlist_function("mj[uvr]?_.*")
        .allowlist_type("mj.*")
        .allowlist_var("mj.*")
        .derive_default(false)
        .layout_tests(false)
        .generate_comments(false)
        .prepend_enum_name(false)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
        .generate()
        .unwrap_or_else(|e| panic!("smfel: bindgen failed on {}: {e}; {HELP}", header.display()));
    let out_dir = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let out = out_dir.join("mujoco_ffi.rs");
    bindings
        .write_to_file(&out)
        .unwrap_or_else(|e| panic!("smfel: cannot write {}: {e}", out.display()));
    if env::var_os("CARGO_FEATURE_RENDER").is_some() {
        osmesa(&out_dir.join("osmesa_ffi.rs"));
    }
}

const OSMESA_HELP: &str = "the `render` feature draws with Mesa's off-screen OpenGL: install the \
Debian package `libosmesa6-dev` (e.g. with `scripts/setup.sh`), or build without the feature \
(`--no-default-features --features cli`)";

/// The feature `render`: bindings of Mesa's off-screen context (`GL/osmesa.h`), linked to
/// `libOSMesa`. MuJoCo's renderer then draws into a context this process owns, with no display.
fn osmesa(out: &Path) {
    let header = ["/usr/include/GL/osmesa.h", "/usr/local/include/GL/osmesa.h"]
        .into_iter()
        .map(PathBuf::from)
        .find(|h| h.is_file())
        .unwrap_or_else(|| panic!("smfel: GL/osmesa.h not found; {OSMESA_HELP}"));
    println!("cargo:rerun-if-changed={}", header.display());
    println!("cargo:rustc-link-lib=dylib=OSMesa");
    bindgen::Builder::default()
        .header(header.to_string_lossy())
        .allowlist_function("OSMesa.*")
        .allowlist_type("OSMesa.*")
        .allowlist_var("OSMESA_.*")
        .allowlist_var("GL_UNSIGNED_BYTE")
        .layout_tests(false)
        .generate_comments(false)
        .generate()
        .unwrap_or_else(|e| {
            panic!(
                "smfel: bindgen failed on {}: {e}; {OSMESA_HELP}",
                header.display()
            )
        })
        .write_to_file(out)
        .unwrap_or_else(|e| panic!("smfel: cannot write {}: {e}", out.display()));
}
