#!/usr/bin/env bash
# See the run (issue 21): the default run of each shipped arm (its preset, 4 s), its video drawn
# by MuJoCo's renderer headless (`smfel render`: video.mp4, 1280×720, 30 fps, the desired pose
# as a translucent ghost), its report.html, and one frame at t = 2 s as a PNG for docs/results.md.
# Writes docs/figures/render/ARM/ (video.mp4, report.html, summary.json) and
# docs/figures/render/ARM.png. About a minute on 2 cores.
#
# scripts/render.sh --bench [REPS]: the renderer's rate instead, frames/s at 640×480 drawn and
# read back but written nowhere (`smfel render --no-output`), for the paper arm and the PUMA,
# with each --gl backend, REPS times each (default 3, interleaved), from a 4 s run logged every
# 10th step; prints one line per repetition. Nothing in docs/ is touched.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --quiet
bin=target/release/smfel
if [ "${1:-}" = "--bench" ]; then
    reps="${2:-3}"
    tmp=$(mktemp -d)
    trap 'rm -rf "$tmp"' EXIT
    for arm in two_link puma560; do
        "$bin" run "models/$arm.xml" --log-every 10 --no-plots --no-baseline --out "$tmp/$arm" > /dev/null
    done
    for rep in $(seq "$reps"); do
        for arm in two_link puma560; do
            for gl in osmesa egl; do
                printf '%s %s rep %s: ' "$arm" "$gl" "$rep"
                "$bin" render "$tmp/$arm" --width 640 --height 480 --gl "$gl" --no-output
            done
        done
    done
    exit 0
fi
# The published frames never come from short runs (--bench above honours SMFEL_DURATION).
unset SMFEL_DURATION
out=docs/figures/render
mkdir -p "$out"
for arm in two_link three_link puma560; do
    # Every 10th step is logged: 100 rows a second are plenty for 30 frames a second.
    "$bin" run "models/$arm.xml" --log-every 10 --force --out "$out/$arm" > /dev/null
    "$bin" render "$out/$arm" --force
    rm -rf "$out/$arm.frames"
    "$bin" render "$out/$arm" --from 2 --to 2 --frames "$out/$arm.frames" > /dev/null
    mv "$out/$arm.frames/frame-000000.png" "$out/$arm.png"
    rmdir "$out/$arm.frames"
    # Kept: video.mp4, report.html (the figures are embedded in it) and summary.json.
    rm -f "$out/$arm"/trajectory.csv "$out/$arm"/*.png
done
