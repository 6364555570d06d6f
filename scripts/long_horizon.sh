#!/usr/bin/env bash
# The long-horizon study of docs/results.md, "Learning that stays bounded": the paper arm
# (models/two_link.xml) for 600 s on MuJoCo under the paper's law (10) and each robust variant of
# [nn.robust], on the default network (5 hidden neurons in +-0.1, alpha = 300) and on
# configs/paper_wide.toml's (200 in +-1, alpha = 25), configs/robust.toml last, with the per-second
# record seconds.csv. Keeps seconds.csv and summary.json of every run in
# docs/figures/long_horizon/NAME/ (the 240 MB trajectory.csv of each run stays in a temporary
# folder and is deleted), then prints the markdown table of docs/results.md and draws
# docs/figures/long_horizon/long_horizon.png (examples/long_horizon.rs).
#
#   scripts/long_horizon.sh [DURATION_S]   (default 600; ARMS_S=120 for the other arms; about
#                                          6 minutes on 2 cores)
set -euo pipefail
# Published numbers never come from short runs: SMFEL_DURATION (docs/commands.md) is for quick checks.
unset SMFEL_DURATION
cd "$(dirname "$0")/.."
duration="${1:-600}"
out=docs/figures/long_horizon
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cargo build --release --quiet --bin smfel --example long_horizon
bin=target/release/smfel

# NAME and the --set / --config arguments of each variant.
variants=(
  "paper|"
  "dead_zone|--set nn.robust.dead_zone_nm=1"
  "e_mod|--set nn.robust.e_mod_kappa=3"
  "sigma_mod|--set nn.robust.sigma=10 --set nn.robust.sigma_w1_radius=3 --set nn.robust.sigma_w2_radius=5"
  "projection|--set nn.robust.projection_b_w1=0.5 --set nn.robust.projection_b_w2=50"
  "adaptive_alpha|--set nn.robust.alpha_gamma=100 --set nn.robust.alpha_nu=0.02 --set nn.robust.alpha_min=50 --set nn.robust.alpha_max=600"
  "e_mod_projection|--set nn.robust.e_mod_kappa=3 --set nn.robust.projection_b_w1=100 --set nn.robust.projection_b_w2=10"
  # configs/paper_wide.toml's network: 200 hidden neurons in +-1, alpha = 25.
  "wide_paper|--config configs/paper_wide.toml"
  "wide_sigma_mod|--config configs/paper_wide.toml --set nn.robust.sigma=10 --set nn.robust.sigma_w1_radius=20 --set nn.robust.sigma_w2_radius=9"
  "robust_preset|--config configs/robust.toml"
)
names=()
for v in "${variants[@]}"; do
  name="${v%%|*}"
  read -r -a args <<< "${v#*|}"
  names+=("$name")
  echo "== $name: ${args[*]:-law (10) as published}" >&2
  # A run that diverges exits 3 and still writes its files; that is a result, not a failure.
  set +e
  "$bin" run models/two_link.xml --duration "$duration" --no-plots --no-baseline \
    --set log.seconds=true "${args[@]}" --out "$tmp/$name" --force > "$tmp/$name.log" 2>&1
  code=$?
  set -e
  if [ "$code" -ne 0 ] && [ "$code" -ne 3 ]; then
    cat "$tmp/$name.log" >&2
    exit "$code"
  fi
  mkdir -p "$out/$name"
  cp "$tmp/$name/seconds.csv" "$tmp/$name/summary.json" "$out/$name/"
  rm -rf "${tmp:?}/$name"
done
target/release/examples/long_horizon "$out" "${names[@]}" | tee "$out/table.md"

# The same preset on the other shipped arms, shorter (ARMS_S, default 120 s): law (10) with each
# arm's preset, and configs/robust.toml on top of it (the three-link arm also with its own alpha).
arms_s="${ARMS_S:-120}"
arms_out="$out/arms"
arms=(
  "three_link_paper|models/three_link.xml|"
  "three_link_robust|models/three_link.xml|--config configs/robust.toml"
  "three_link_robust_arm_alpha|models/three_link.xml|--config configs/robust.toml --set nn.alpha=[74.0,74.0,18.0]"
  "puma560_paper|models/puma560.xml|"
  "puma560_robust|models/puma560.xml|--config configs/robust.toml"
)
arm_names=()
for v in "${arms[@]}"; do
  IFS='|' read -r name model rest <<< "$v"
  read -r -a args <<< "$rest"
  arm_names+=("$name")
  echo "== $name ($arms_s s): ${args[*]:-law (10) as published}" >&2
  set +e
  "$bin" run "$model" --duration "$arms_s" --no-plots --no-baseline \
    --set log.seconds=true "${args[@]}" --out "$tmp/$name" --force > "$tmp/$name.log" 2>&1
  code=$?
  set -e
  if [ "$code" -ne 0 ] && [ "$code" -ne 3 ]; then
    cat "$tmp/$name.log" >&2
    exit "$code"
  fi
  mkdir -p "$arms_out/$name"
  cp "$tmp/$name/seconds.csv" "$tmp/$name/summary.json" "$arms_out/$name/"
  rm -rf "${tmp:?}/$name"
done
target/release/examples/long_horizon --title "Three-link and PUMA 560 arms, $arms_s s" \
  "$arms_out" "${arm_names[@]}" | tee "$arms_out/table.md"
scripts/adaptive_alpha.sh
