#!/usr/bin/env bash
# The transfer study (issue 17): learn, freeze, new references. For every arm (the paper's
# two-link arm, the three-link arm, the PUMA 560 with its six joints), every learning controller
# and every learning time (30, 100, 300 s) one run of configs/model_learning.toml laid over the
# arm's preset: learning on its relative multisine, then frozen 20 s each on the training
# reference and five held-out ones (periods × 0.7, amplitudes × 1.25, offset shifted by 0.3 of
# the preset's amplitude, another multisine, min-jerk moves; the phases of the preset). The PD
# baseline runs the same phases.
#
# Writes docs/figures/transfer/: ARM/CONTROLLER_LEARNs/{summary.json,run.txt}; table.csv (long
# format, one row per run, phase and joint: the phase's RMS e, PD alone's on the same phase, the
# ratios to the last learning phase (whole, and its end window as long as a frozen phase
# measures: the claim's bound) and to PD, SMSE of −τn against τ*); frozen_error.png and
# tau_n_vs_tau_star.png (examples/transfer_figure.rs: the held-out frozen RMS e against the
# learning time per controller, and −τn against τ* over a held-out phase of the 300 s gradient
# run on the paper arm, whose trajectory.csv is kept for it). 63 runs; the 54 without
# gradient_shared took 28 min wall on 2 cores
# shared with other builds (2026-12-17); single runs 19 s (two-link) to 63 s (PUMA) for 420 s.
# SMFEL_BIN overrides the binary (default target/release/smfel); JOBS the parallel runs (2).
set -euo pipefail
# Published numbers never come from short runs: SMFEL_DURATION (docs/commands.md) is for quick checks.
unset SMFEL_DURATION
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --quiet
cargo build --release --quiet --example transfer_figure
bin=${SMFEL_BIN:-target/release/smfel}
jobs=${JOBS:-2}
out=docs/figures/transfer
mkdir -p "$out"
controller_sets() {
    case $1 in
    gradient_arm) echo "--set sim.controller=fel_gradient" ;;
    law10_e_de) echo "--set sim.controller=smfel --set nn.inputs=[\"e\",\"de\"] --set nn.hidden=5 \
--set nn.init_range=0.1" ;;
    law10_arm) echo "--set sim.controller=smfel" ;;
    robust_arm) echo "--set sim.controller=smfel --set nn.robust.sigma=10 \
--set nn.robust.sigma_w1_radius=12 --set nn.robust.sigma_w2_radius=7 --set nn.robust.leak_bias=true \
--set nn.robust.projection_b_w1=4 --set nn.robust.projection_b_w2=2" ;;
    gradient_shared) echo "--set sim.controller=fel_gradient --set nn.shared_hidden=true" ;;
    gradient_arm_rbf) echo "--set sim.controller=fel_gradient --set nn.network=rbf" ;;
    law10_arm_rbf) echo "--set sim.controller=smfel --set nn.network=rbf" ;;
    esac
}
arms=${ARMS:-"two_link three_link puma560"}
controllers=${CONTROLLERS:-"gradient_arm gradient_shared law10_e_de law10_arm robust_arm gradient_arm_rbf law10_arm_rbf"}
learns=${LEARNS:-"30 100 300"}
run() {
    local arm=$1 ctl=$2 learn=$3 dir=$out/$1/$2_$3s log=none
    mkdir -p "$dir"
    # The preset with its learning phase (the first) lasting $learn s: config.toml.
    sed "0,/^duration_s = 300.0/s//duration_s = $learn.0/" configs/model_learning.toml > "$dir/config.toml"
    # The figure's run keeps its trajectory (every 10th step).
    if [[ $arm == two_link && $ctl == gradient_arm && $learn == 300 ]]; then log=csv; fi
    # shellcheck disable=SC2046
    "$bin" run "models/$arm.xml" --config "$dir/config.toml" \
        $(controller_sets "$ctl") --log-format "$log" --log-every 10 --no-plots --force \
        --out "$dir" > "$dir/run.txt" 2>&1 || echo "FAILED: $dir (see run.txt)"
    echo "$dir"
}
for arm in $arms; do
    for ctl in $controllers; do
        for learn in $learns; do
            while (($(jobs -rp | wc -l) >= jobs)); do wait -n; done
            run "$arm" "$ctl" "$learn" &
        done
    done
done
wait
# table.csv, long format: one row per run, phase and joint. Empty where a run diverged.
{
    echo "arm,controller,learn_s,phase,reference,learn,joint,rms_e_mrad,pd_rms_e_mrad,\
ratio_to_learning,ratio_to_pd,smse,w1_norm_initial,w1_norm_final,w2_norm_initial,w2_norm_final,status,\
learning_end_rms_e_mrad,ratio_to_learning_end"
    for s in "$out"/*/*/summary.json; do
        d=${s%/summary.json}
        arm=$(basename "$(dirname "$d")")
        name=$(basename "$d")
        ctl=${name%_*s}
        learn=${name##*_}
        # The reference names follow the phases of configs/model_learning.toml.
        jq -r --arg arm "$arm" --arg ctl "$ctl" --arg learn "${learn%s}" '
          ["learning", "train", "period_x0.7", "amplitude_x1.25", "offset_shift_0.3", "multisine_2", "min_jerk"] as $names
          | def norm: if . == null then null else (map(. * .) | add | sqrt) end;
          def mul($a; $b): if $a == null or $b == null then null else $a * $b end;
          def div($a; $b): if $a == null or $b == null or $b == 0 then null else $a / $b end;
          .status as $status
          | .initial_weights as $w0 | .final_weights as $w
          | .phases as $p
          | ([range(0; $p | length) | select($p[.].learn)] | last) as $last
          | range(0; $p | length) as $i
          | $p[$i] as $ph
          | range(0; $ph.metrics | length) as $j
          | $ph.metrics[$j] as $m
          | ($p[$last].metrics[$j].rms_e_rad) as $lr
          | ($p[$last].metrics[$j].end_rms_e_rad) as $le
          | ($ph.baseline_rms_e_rad[$j]) as $pd
          | [$arm, $ctl, ($learn | tonumber), $i, $names[$i], $ph.learn, $j + 1,
             mul($m.rms_e_rad; 1000), mul($pd; 1000), div($m.rms_e_rad; $lr),
             div($m.rms_e_rad; $pd), $m.model_smse,
             ($w0[$j].w1 | flatten | norm), ($w[$j].w1 | flatten | norm),
             ($w0[$j].w2 | norm), ($w[$j].w2 | norm), ($status.state),
             mul($le; 1000), div($m.rms_e_rad; $le)]
          | @csv' "$s"
    done
} > "$out/table.csv"
echo "wrote $out/table.csv ($(($(wc -l < "$out/table.csv") - 1)) rows)"
target/release/examples/transfer_figure "$out/table.csv" models/two_link.xml \
    "$out/two_link/gradient_arm_300s" "$out"
# The figure's CSV is kept (tau_n_vs_tau_star.csv), its run's trajectory (~4 MB) not.
rm -f "$out/two_link/gradient_arm_300s/trajectory.csv"
