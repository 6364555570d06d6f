#!/usr/bin/env bash
# Regenerates docs/figures/compare_study/: the default `smfel compare` study on the paper arm
# (every controller under every scenario kind, seeds 1..3, on MuJoCo): compare.csv,
# compare_summary.csv, compare_table.md, compare_errors.png, compare_heatmap.png, and the
# wall time in time.txt. The cells/ folders (one full run each) stay out of git (.gitignore).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release
bin=target/release/smfel
out=docs/figures/compare_study
start=$(date +%s.%N)
"$bin" compare models/two_link.xml --out "$out" --force
end=$(date +%s.%N)
printf 'smfel compare (default study, %s cores): %.1f s wall\n' "$(nproc)" \
  "$(echo "$end - $start" | bc)" | tee "$out/time.txt"
