#!/usr/bin/env bash
# The gain law (10) acts through: identity (15)'s effective gain α(1 + Σ_i A_i w2_i²) per joint,
# mean, min and max over t ≥ 1 s of network.csv, for configs/paper_wide.toml (200 neurons in ±1,
# α = 25) on seeds 1-3 and for the default preset (5 neurons in ±0.1, α = 300).
# Usage: scripts/effective_gain.sh [OUT] (default out/effective_gain).
set -euo pipefail
# Its numbers are docs/results.md's: SMFEL_DURATION (docs/commands.md) would shorten the 4 s runs.
unset SMFEL_DURATION
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --quiet
out=${1:-out/effective_gain}
gain() {
    # Columns by name: alpha_j and sum_a_w2_sq_j.
    awk -F, -v label="$1" 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
        $1 >= 1.0 {
            for (j = 1; j <= 2; j++) {
                g = $(col["alpha" j]) * (1 + $(col["sum_a_w2_sq" j]))
                s[j] += g
                if (n == 0 || g < lo[j]) lo[j] = g
                if (n == 0 || g > hi[j]) hi[j] = g
            }
            n++
        }
        END { printf "%-22s joint 1: mean %5.0f (%4.0f-%4.0f)   joint 2: mean %5.0f (%4.0f-%4.0f) N m/s\n",
              label, s[1] / n, lo[1], hi[1], s[2] / n, lo[2], hi[2] }' "$2"
}
for seed in 1 2 3; do
    target/release/smfel run models/two_link.xml --config configs/paper_wide.toml --no-plots \
        --no-baseline --set log.network=true --set nn.seed=$seed --force \
        --out "$out/paper_wide_seed$seed" > /dev/null
    gain "paper_wide, seed $seed" "$out/paper_wide_seed$seed/network.csv"
done
target/release/smfel run models/two_link.xml --no-plots --no-baseline --set log.network=true \
    --force --out "$out/default" > /dev/null
gain "default (alpha = 300)" "$out/default/network.csv"
