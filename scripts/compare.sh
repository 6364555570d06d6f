#!/usr/bin/env bash
# Regenerates the default `smfel compare` study on the paper arm (every controller and the
# smfel+robust, smfel+auto presets under every scenario kind, seeds 1..3, on MuJoCo) at three
# horizons, 4 s, 30 s and 120 s (the scenarios' start times scale with the run):
# docs/figures/compare_study/ (4 s), docs/figures/compare_study_30s/, compare_study_120s/, each
# with compare.csv, compare_summary.csv, compare_table.md, compare_errors.png,
# compare_heatmap.png, and the wall time in time.txt. The cells/ folders (one run each) and the
# study pages stay out of git (.gitignore).
#
#   scripts/compare.sh [DURATION_S...]     (default: 4 30 120)
set -euo pipefail
# Published numbers never come from short runs: SMFEL_DURATION (docs/commands.md) is for quick checks.
unset SMFEL_DURATION
cd "$(dirname "$0")/.."
cargo build --release
bin=target/release/smfel
durations=("$@")
[ ${#durations[@]} -gt 0 ] || durations=(4 30 120)
for d in "${durations[@]}"; do
  out=docs/figures/compare_study
  [ "$d" = 4 ] || out="docs/figures/compare_study_${d}s"
  start=$(date +%s.%N)
  "$bin" compare models/two_link.xml --duration "$d" --out "$out" --force --no-report
  end=$(date +%s.%N)
  awk -v a="$start" -v b="$end" -v c="$(nproc)" -v d="$d" \
    'BEGIN { printf "smfel compare (default study, %s s, %s cores): %.1f s wall\n", d, c, b - a }' \
    | tee "$out/time.txt"
done
