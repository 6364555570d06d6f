#!/usr/bin/env bash
# The adaptive-alpha variant of scripts/long_horizon.sh, once more with the network diagnostics
# on, to see alpha itself: docs/figures/long_horizon/adaptive_alpha/alpha.csv holds, per second
# and joint, the smallest, largest and last alpha(k) of the second (from network.csv, which
# is ~200 MB and stays in a temp dir). The run is the same as in long_horizon.sh (the
# diagnostics change nothing in it; tests/ablations.rs checks that).
set -euo pipefail
# Published numbers never come from short runs: SMFEL_DURATION (docs/commands.md) is for quick checks.
unset SMFEL_DURATION
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release
bin=target/release/smfel
out=docs/figures/long_horizon/adaptive_alpha
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
set +e
"$bin" run models/two_link.xml --duration "${DURATION_S:-600}" --no-plots --no-baseline \
  --log-format none --set log.network=true \
  --set nn.robust.alpha_gamma=100 --set nn.robust.alpha_nu=0.02 \
  --set nn.robust.alpha_min=50 --set nn.robust.alpha_max=600 \
  --out "$tmp/run" --force > "$tmp/run.log" 2>&1
code=$?
set -e
if [ "$code" -ne 0 ] && [ "$code" -ne 3 ]; then
  cat "$tmp/run.log" >&2
  exit "$code"
fi
mkdir -p "$out"
awk -F, '
  NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "alpha1") a1 = i; if ($i == "alpha2") a2 = i }
            print "t_s,joint,alpha_min,alpha_max,alpha_last"; next }
  { s = int($1 + 1e-9)
    if (s != cur && NR > 2) flush()
    cur = s
    for (j = 1; j <= 2; j++) {
      v = (j == 1) ? $a1 : $a2
      if (n == 0 || v < lo[j]) lo[j] = v
      if (n == 0 || v > hi[j]) hi[j] = v
      last[j] = v
    }
    n++ }
  function flush() { for (j = 1; j <= 2; j++) printf "%d,%d,%.6g,%.6g,%.6g\n", cur, j, lo[j], hi[j], last[j]; n = 0 }
  END { flush() }' "$tmp/run/network.csv" > "$out/alpha.csv"
echo "alpha per second in $out/alpha.csv ($(($(wc -l < "$out/alpha.csv") - 1)) rows)"
