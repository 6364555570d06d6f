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
#
# Crates come from crates.io through cargo. Runs as root, or through sudo when it exists.
set -euo pipefail

packages=(libmujoco-dev libclang-dev fonts-dejavu-core valgrind libosmesa6-dev libegl1 libegl-mesa0 ffmpeg chromium jq)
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
