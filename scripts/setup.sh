#!/usr/bin/env bash
# Installs what smfel needs on Debian bookworm, and nothing that is already there.
#
#   libmujoco-dev      MuJoCo 2.2.2 headers and libmujoco.so (the physics engine)
#   libclang-dev       libclang for bindgen, which generates the FFI in build.rs
#   fonts-dejavu-core  the TTF font the PNG figures are drawn with (no fontconfig needed)
#   valgrind           memcheck of the FFI layer in scripts/test.sh
#   libosmesa6-dev     Mesa's off-screen OpenGL, for MuJoCo's renderer (`smfel render`,
#                      the default feature `render`)
#   libegl1 libegl-mesa0  surfaceless EGL, `smfel render --gl egl` (opened at run time, not
#                      linked; tests/render.rs draws with it)
#   chromium           headless, loads report.html in tests/report_html.rs (no test runs
#                      without it; the program never calls it)
#   jq                 reads summary.json in scripts/transfer.sh (no test needs it)
#   ffmpeg             encodes the rendered frames to H.264 (`smfel render`; its ffprobe checks
#                      the videos in the tests)
#   libmujoco-samples  only with --bench: mujoco-testspeed, which scripts/scale.sh times
#                      beside `smfel bench` (no test needs it)
#   python3 python3-venv python3-dev  the Python package's venv and its build (below)
#
# Crates come from crates.io through cargo; the Python tools (maturin, numpy, pandas, polars,
# pytest, matplotlib, pinned below) from PyPI through pip, into .venv/. Runs as root, or through
# sudo when it exists.
set -euo pipefail

packages=(libmujoco-dev libclang-dev fonts-dejavu-core valgrind libosmesa6-dev libegl1 libegl-mesa0 ffmpeg chromium jq
          python3 python3-venv python3-dev)
if [ "${1:-}" = "--bench" ]; then
  packages+=(libmujoco-samples)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  if [ "$(id -u)" -eq 0 ]; then
    sudo=()
  elif command -v sudo >/dev/null 2>&1; then
    sudo=(sudo)
  else
    echo "error: need root (or sudo) to install: ${missing[*]}" >&2
    exit 1
  fi
  echo "setup: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update -qq
  "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if ! command -v cargo >/dev/null 2>&1; then
  echo "error: cargo not found; install the Rust toolchain (rustup) first" >&2
  exit 1
fi

# ---- Python (issue 23): the package `smfel` (python/, PyO3 + maturin) in a venv `.venv/` in the
# repo (gitignored), with the pinned tools its tests use, installed only when missing; then the
# extension built into it (`maturin develop --release`). SMFEL_PYTHON picks the interpreter
# (CPython >= 3.9; default python3). matplotlib is used only by examples/python/ (paper.py and
# paper.ipynb) and python/tests/test_notebook.py, which runs the notebook and checks its
# figures: pinned here so that the test always runs, rather than skipping where it is missing.
cd "$(dirname "$0")/.."
python_pins=(maturin==1.16.0 numpy==2.4.6 pandas==3.1.2 polars==2.2.0 pytest==9.2.0 matplotlib==3.11.2)
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv (${SMFEL_PYTHON:-python3})" >&2
  "${SMFEL_PYTHON:-python3}" -m venv .venv
fi
missing_py=()
for pin in "${python_pins[@]}"; do
  if ! .venv/bin/python -m pip show -q "${pin%%==*}" >/dev/null 2>&1 ||
     [ "$(.venv/bin/python -m pip show "${pin%%==*}" 2>/dev/null | sed -n 's/^Version: //p')" != "${pin#*==}" ]; then
    missing_py+=("$pin")
  fi
done
if ((${#missing_py[@]})); then
  echo "setup: pip installing ${missing_py[*]}" >&2
  .venv/bin/python -m pip install -q "${missing_py[@]}"
fi
echo "setup: building the Python extension (maturin develop --release)" >&2
(cd python && VIRTUAL_ENV="$PWD/../.venv" ../.venv/bin/maturin develop --release -q)
