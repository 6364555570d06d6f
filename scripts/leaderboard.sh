#!/usr/bin/env bash
# The robustness leaderboard of the paper arm (models/two_link.xml) on MuJoCo, RealAIGym-style:
# every controller and the smfel+robust and smfel+auto presets (configs/robust.toml,
# configs/auto.toml) under every criterion of
# `smfel compare --levels` (src/study/compare/levels.rs: payload, friction, disturbance ±,
# sensor_noise, actuator delay, torque_response ±, torque_noise, pulses, parameter_error ±), each
# swept from no perturbation to its documented maximum, seeds 1..3, 30 s per cell, success when
# the max-joint RMS e after the transient is <= 10 mrad. The cells run in out/leaderboard/ (each
# keeps its summary.json only, no trajectory); docs/figures/leaderboard/DURATIONs/ gets
# leaderboard.md, leaderboard.csv, robustness.csv, robustness_curves.png and the wall time
# (time.txt). Prints the table and the wall time.
#
#   scripts/leaderboard.sh [LEVELS] [DURATION_S]   (default 6 levels, 30 s: 1863 cells; the
#                                                 issue's 11 levels are 3483 cells, about twice
#                                                 as long)
#
# Shardable on several machines that share out/leaderboard (each runs one shard, then one merges):
#   smfel compare ... --shard K/N     then     smfel compare --merge out/leaderboard/shard-*-of-N --out out/leaderboard
set -euo pipefail
# Published numbers never come from short runs: SMFEL_DURATION (docs/commands.md) is for quick checks.
unset SMFEL_DURATION
cd "$(dirname "$0")/.."
levels="${1:-6}"
duration="${2:-30}"
out="out/leaderboard/${duration}s"
docs="docs/figures/leaderboard/${duration}s"
cargo build --release --quiet --bin smfel
mkdir -p "$(dirname "$out")"
start=$(date +%s.%N)
target/release/smfel compare models/two_link.xml --levels "$levels" --duration "$duration" \
  --controllers pd,pid,smc,computed_torque,integrator,fel_gradient,smfel,smfel+robust,smfel+auto \
  --seeds 1..3 --out "$out" --force | tee "out/leaderboard/${duration}s.txt"
end=$(date +%s.%N)
mkdir -p "$docs"
cp "$out/leaderboard.md" "$out/leaderboard.csv" "$out/robustness.csv" "$out/robustness_curves.png" \
  "$docs/"
awk -v a="$start" -v b="$end" -v l="$levels" -v d="$duration" \
  'BEGIN { printf "wall time: %.1f s (%s levels, %s s per cell)\n", b - a, l, d }' | tee "$docs/time.txt"
