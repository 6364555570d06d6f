#!/usr/bin/env bash
# Learn, freeze, new reference (issue 17): the preset configs/model_learning_two_link.toml
# (240 s of learning on a multisine, then frozen 20 s on it and 20 s on the paper's (24)) with
# the gradient law on whole-arm inputs, and the same phases with law (10) on its own inputs
# (e, de) and on the whole-arm inputs. Writes docs/figures/model_learning/NAME/ (summary.json,
# the claims table in run.txt) and prints the per-phase table. About a minute on 2 cores.
set -euo pipefail
# Published numbers never come from short runs: SMFEL_DURATION (docs/commands.md) is for quick checks.
unset SMFEL_DURATION
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --quiet
bin=target/release/smfel
out=docs/figures/model_learning
mkdir -p "$out"
run() {
    local name=$1
    shift
    mkdir -p "$out/$name"
    "$bin" run models/two_link.xml --config configs/model_learning_two_link.toml \
        --log-format none --no-plots --force --out "$out/$name" "$@" > "$out/$name/run.txt" 2>&1
}
run gradient_arm
run law10_e_de --set sim.controller=smfel --set 'nn.inputs=["e","de"]' --set nn.hidden=5 \
    --set nn.init_range=0.1
run law10_arm --set sim.controller=smfel
# One network with two outputs (a shared hidden layer) instead of one per joint: 50 neurons (half
# the parameters of two networks of 50) and 100 (as many hidden neurons as the two together).
run gradient_shared --set nn.shared_hidden=true
run gradient_shared_100 --set nn.shared_hidden=true --set nn.hidden=100
run law10_shared --set sim.controller=smfel --set nn.shared_hidden=true
# The two gradient networks from two more initial draws.
for seed in 2 3; do
    run "gradient_arm_seed$seed" --set nn.seed=$seed
    run "gradient_shared_seed$seed" --set nn.shared_hidden=true --set nn.seed=$seed
done
# The same, after 30 s and 120 s of learning instead of 240 s.
held_out='{kind="sinusoid", offset_rad=[-0.77, -0.8], amplitude_rad=[0.8, -0.8], period_s=1.6, phase_rad=-1.5707963267948966}'
for learn in 30 120; do
    run "gradient_arm_${learn}s" --set "phases=[{duration_s=$learn}, {duration_s=20, learn=false}, \
{duration_s=20, learn=false, trajectory=$held_out}]"
done
for name in gradient_arm gradient_arm_30s gradient_arm_120s law10_e_de law10_arm gradient_shared \
    gradient_shared_100 law10_shared gradient_arm_seed2 gradient_shared_seed2 gradient_arm_seed3 \
    gradient_shared_seed3; do
    echo "== $name"
    grep -E "model was learned|predicts the inverse" "$out/$name/run.txt" || true
done
# The RBF network's centres and width (issue 17: they were one untuned setting): the gradient law
# on 50, 200 and 800 seeded random centres, widths 0.25-2 (scaled-input units) and two learning
# rates, the same phases (docs/figures/model_learning/rbf_sweep/sweep.csv; about 10 minutes).
"$bin" sweep models/two_link.xml --config configs/model_learning_two_link.toml \
    --set 'nn.network="rbf"' --param nn.rbf_width --values 0.25,0.5,1,2 \
    --param nn.hidden --values 50,200,800 --param nn.eta --values 0.03,0.3 \
    --log-format none --force --out "$out/rbf_sweep" > "$out/rbf_sweep.txt" 2>&1
