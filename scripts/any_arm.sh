#!/usr/bin/env bash
# One design for any arm (issue 18): configs/auto.toml against each shipped arm's hand-tuned
# preset over 120 s on MuJoCo, and configs/auto.toml alone on three arms no preset has seen
# (models/generated/: a light planar four-link arm, a heavy planar two-link arm, a spatial
# five-joint arm with a two-joint wrist; link masses from 0.1 to 20 kg). Prints, per run and
# joint, the five long-run properties (W, tau, e, tau_c, dtau: src/report/long_horizon.rs) as
# read from the claims of its summary.json, and keeps each run's summary.json (with the derived
# numbers under "design") and seconds.csv in OUT/NAME/. The paper arm's auto design also runs
# 600 s (two_link_auto_600s: the long-run target of issue 18).
# The user arm (models/user_arm.xml, a shipped arm) runs too, and so do the two arms of
# tests/models/ (pedestal_arm, wrist6: a new user's own MJCF, issue 22), which no rule constant
# was chosen on (held_out_*).
# Usage: scripts/any_arm.sh [OUT] (default docs/figures/any_arm). Needs jq.
set -euo pipefail
# Published numbers never come from short runs: SMFEL_DURATION (docs/commands.md) is for quick checks.
unset SMFEL_DURATION
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --quiet
out=${1:-docs/figures/any_arm}
mkdir -p "$out"
start=$(date +%s.%N)
duration=120
run() { # NAME MODEL ARGS... (DURATION in the environment overrides $duration)
    local name=$1 model=$2
    shift 2
    target/release/smfel run "$model" "$@" --duration "${DURATION:-$duration}" --set log.seconds=true \
        --set log.trajectory=none --no-plots --no-baseline --force --out "$out/$name" > /dev/null || true
}
for arm in two_link three_link puma560; do
    run "${arm}_auto" "models/$arm.xml" --config configs/auto.toml &
    run "${arm}_preset" "models/$arm.xml" &
    wait
done
# The user arm's preset (configs/user_arm.toml) gives no gains: it is meant for configs/auto.toml.
run user_arm_auto models/user_arm.xml --config configs/auto.toml &
DURATION=600 run two_link_auto_600s models/two_link.xml --config configs/auto.toml &
run held_out_pedestal_arm_auto tests/models/pedestal_arm.xml --config configs/auto.toml
run held_out_wrist6_auto tests/models/wrist6.xml --config configs/auto.toml
for arm in light_four_link heavy_two_link spatial_wrist; do
    run "${arm}_auto" "models/generated/$arm.xml" --config configs/auto.toml
done
wait
# The ablation of the boundary layer: each 120 s auto run again with the δ of the rule before
# 2026-12-18, δ_j = ρ_j / 3000 s (ρ_j from the run's own design), all else as derived.
thin() { # NAME MODEL
    local d
    d=$(jq -r '[.design.joints[].rate_used_nm_s / 3000 | tostring] | join(",")' "$out/$1/summary.json")
    run "${1}_thin_delta" "$2" --config configs/auto.toml --set "nn.delta=[$d]"
}
for arm in two_link three_link puma560 user_arm; do
    thin "${arm}_auto" "models/$arm.xml" &
done
wait
for arm in light_four_link heavy_two_link spatial_wrist; do
    thin "${arm}_auto" "models/generated/$arm.xml" &
done
thin held_out_pedestal_arm_auto tests/models/pedestal_arm.xml &
thin held_out_wrist6_auto tests/models/wrist6.xml &
wait
table="$out/table.md"
{
    echo "| run | properties met (W, τ, e, τc, Δτ) per joint | all five on every joint |"
    echo "| --- | --- | --- |"
    for s in "$out"/*/summary.json; do
        name=$(basename "$(dirname "$s")")
        jq -r --arg name "$name" '
            [.claims[] | select(.claim | startswith("long run"))]
            | group_by(.joint)
            | map(map(if .pass == true then "✓" elif .pass == false then "✗" else "–" end) | join(""))
            | "| \($name) | \(join(" / ")) | \(if (join("") | test("^✓+$")) then "yes" else "no" end) |"' "$s"
    done
} > "$table"
cat "$table"
# std(Δτ)/std(Δτ*), RMS e over the last 10 s and the largest τc share per joint, from the claims.
chatter="$out/chatter.md"
{
    echo "| run | std(Δτ)/std(Δτ*) per joint | RMS e, last 10 s (mrad) | max τc share (%) |"
    echo "| --- | --- | --- | --- |"
    for s in "$out"/*/summary.json; do
        name=$(basename "$(dirname "$s")")
        jq -r --arg name "$name" '
            def of(p): [.claims[] | select(.claim | startswith(p)) | .this_run
                | gsub("max |×| mrad| %"; "") | gsub(" "; "")
                | if test("^[0-9.]+$") then . else "–" end] | join(" / ");
            "| \($name) | \(of("long run (Δτ)")) | \(of("long run (e)")) | \(of("long run (τc)")) |"' "$s"
    done
} > "$chatter"
cat "$chatter"
awk -v a="$start" -v b="$(date +%s.%N)" -v c="$(nproc)" \
    'BEGIN { printf "wall time: %.1f s on %s cores (runs only, after the build)\n", b - a, c }' | tee "$out/time.txt"
