#!/usr/bin/env bash
# The output band of "auto" (issue 18): configs/auto.toml over 120 s on the six arms of
# scripts/any_arm.sh with nn.robust.auto_output_band_nm = [1, 80] (the default: joints whose
# peak ideal torque lies in the band keep the base output layer), and with one-point bands
# [20, 20], [40, 40], [80, 80] (every joint's output layer scaled by max |tau*_j| / T). Writes
# OUT/band_LOW_HIGH/ARM/summary.json and OUT/table.md: per band and arm the five long-run properties
# (W, tau, e, tau_c, dtau) per joint, and the count of joints meeting all five.
# Usage: scripts/output_band.sh [OUT] (default docs/figures/any_arm/output_band). Needs jq.
set -euo pipefail
# Published numbers never come from short runs: SMFEL_DURATION (docs/commands.md) is for quick checks.
unset SMFEL_DURATION
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --quiet
out=${1:-docs/figures/any_arm/output_band}
jobs=${JOBS:-2}
mkdir -p "$out"
start=$(date +%s.%N)
arms="two_link:models/two_link.xml three_link:models/three_link.xml puma560:models/puma560.xml
heavy_two_link:models/generated/heavy_two_link.xml spatial_wrist:models/generated/spatial_wrist.xml
light_four_link:models/generated/light_four_link.xml"
bands="1,80 20,20 40,40 80,80"
for band in $bands; do
    for a in $arms; do
        name=${a%%:*} model=${a#*:}
        while (($(jobs -rp | wc -l) >= jobs)); do wait -n; done
        target/release/smfel run "$model" --config configs/auto.toml --duration 120 \
            --set "nn.robust.auto_output_band_nm=[$band]" --set log.seconds=true \
            --set log.trajectory=none --no-plots --no-baseline --force \
            --out "$out/band_${band/,/_}/$name" > /dev/null || true &
    done
done
wait
{
    echo "| band (N·m) | arm | properties met (W, τ, e, τc, Δτ) per joint | joints meeting all five |"
    echo "| --- | --- | --- | --- |"
    for band in $bands; do
        for a in $arms; do
            name=${a%%:*}
            jq -r --arg band "[${band/,/, }]" --arg name "$name" '
                [.claims[] | select(.claim | startswith("long run"))] | group_by(.joint)
                | map(map(if .pass == true then "✓" elif .pass == false then "✗" else "–" end) | join(""))
                | "| \($band) | \($name) | \(join(" / ")) | \(map(select(test("^✓+$"))) | length)/\(length) |"' \
                "$out/band_${band/,/_}/$name/summary.json"
        done
    done
} > "$out/table.md"
# The claims are in each summary.json; the per-second logs (8 MB in all) are not kept.
rm -f "$out"/band_*/*/seconds.csv
cat "$out/table.md"
awk -v a="$start" -v b="$(date +%s.%N)" -v c="$(nproc)" \
    'BEGIN { printf "wall time: %.1f s on %s cores (runs only, after the build)\n", b - a, c }' | tee "$out/time.txt"
