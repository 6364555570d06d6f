#!/usr/bin/env bash
# Regenerates every figure and number docs/results.md shows, on MuJoCo:
#   docs/figures/default/  the default preset (α = 300), 4 s
#   docs/figures/paper/    the paper preset (α = 25), 4 s
#   docs/figures/alpha_sweep/, alpha_high/  the α sweeps of the findings of docs/results.md
#   docs/figures/long/     the default preset over 30 s (weight drift)
#   docs/figures/alpha_map/            hidden × init_range × α × 5 seeds, the α = 25 map
#   docs/figures/alpha_map_init*/      its hidden × α heat maps at one init_range each
#   docs/figures/compare*/ smfel against PD alone and computed torque (exact and wrong model)
#   docs/figures/three_link/, puma560/  the other shipped arms with their presets
#   docs/figures/*_same_alpha/          the same arms with the paper arm's α and δ everywhere
#   docs/figures/*_one_alpha/           the same arms with one α scaled to the arm
#   docs/figures/ablations*/            every controller on the paper arm, 4 s and 30 s
#   docs/figures/frozen_*/              learning for 3 s, then the weights frozen for 2 s
#   docs/figures/check*.txt             the analytic model against the engine, per arm
#   docs/figures/windup/                law (10) and configs/robust.toml under a torque limit
# trajectory.csv files stay out of git (.gitignore); rerun this to get them.
set -euo pipefail
# Published numbers never come from short runs: SMFEL_DURATION (docs/commands.md) is for quick checks.
unset SMFEL_DURATION
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release
bin=target/release/smfel
"$bin" run models/two_link.xml --out docs/figures/default --force
"$bin" run models/two_link.xml --config configs/paper.toml --out docs/figures/paper --force
"$bin" sweep models/two_link.xml --config configs/paper_wide.toml --param nn.seed --values 1,2,3,4,5 \
  --out docs/figures/paper_wide --force
"$bin" run models/two_link.xml --duration 30 --set log.network=true --out docs/figures/long --force
"$bin" sweep models/two_link.xml --param nn.alpha --values 25,50,100,200,300,500,1000 \
  --out docs/figures/alpha_sweep --force
"$bin" sweep models/two_link.xml --param nn.alpha --values 3000,10000,100000 \
  --set sim.max_abs_dq_rad_s=1e6 --out docs/figures/alpha_high --force
"$bin" sweep models/two_link.xml --param nn.hidden --values 5,50,200 \
  --param nn.init_range --values 0.1,1 --param nn.alpha --values 25,100,300 --seeds 1..5 \
  --no-baseline --out docs/figures/alpha_map --force
for init in 0.1 1; do
  "$bin" sweep models/two_link.xml --param nn.hidden --values 5,50,200 \
    --param nn.init_range --values $init --param nn.alpha --values 25,100,300 --seeds 1..5 \
    --no-baseline --out "docs/figures/alpha_map_init$init" --force
done
"$bin" sweep models/two_link.xml --param sim.controller --values smfel,pd,computed_torque \
  --out docs/figures/compare --force
"$bin" sweep models/two_link.xml --param sim.controller --values computed_torque \
  --set "computed_torque.mass_scale=[0.8, 1.2]" --out docs/figures/compare_wrong_model --force
for arm in three_link puma560; do
  "$bin" run "models/$arm.xml" --out "docs/figures/$arm" --force
  "$bin" run "models/$arm.xml" --set nn.alpha=300 --set nn.delta=0.05 --no-plots \
    --out "docs/figures/${arm}_same_alpha" --force
  "$bin" run "models/$arm.xml" --set sim.controller=computed_torque --no-plots --no-baseline \
    --out "docs/figures/${arm}_computed_torque" --force
done
"$bin" run models/three_link.xml --set nn.alpha=74 --set nn.delta=0.0123 --no-plots \
  --out docs/figures/three_link_one_alpha --force
"$bin" run models/puma560.xml --set nn.alpha=60 --set nn.delta=0.01 --no-plots \
  --out docs/figures/puma560_one_alpha --force
"$bin" sweep models/two_link.xml --param sim.controller \
  --values smfel,pd,integrator,pid,smc,fel_gradient,computed_torque --out docs/figures/ablations --force
"$bin" sweep models/two_link.xml --param sim.controller --duration 30 \
  --values smfel,integrator,fel_gradient --out docs/figures/ablations_30s --force
# Learning for 3 s, then frozen for 2 s, against the same run still learning: RMS e over
# [3, 5) s is the summary's "after the transient" with metrics.transient_s = 3.
for c in smfel integrator fel_gradient; do
  for mode in frozen learning; do
    freeze=(); [ $mode = frozen ] && freeze=(--set nn.freeze_after_s=3)
    "$bin" run models/two_link.xml --set sim.controller=$c "${freeze[@]}" \
      --set metrics.transient_s=3 --set log.network=true --duration 5 --no-baseline --no-plots \
      --out "docs/figures/${mode}_$c" --force
    "$bin" run models/two_link.xml --set sim.controller=$c "${freeze[@]}" \
      --set 'nn.inputs=["e","de","q_des","dq_des"]' \
      --set metrics.transient_s=3 --duration 5 --no-baseline --no-plots \
      --out "docs/figures/${mode}_${c}_4inputs" --force
  done
done
"$bin" run models/two_link.xml --set sim.controller=pd --set metrics.transient_s=3 --duration 5 \
  --no-baseline --no-plots --out docs/figures/learning_pd --force
"$bin" check models/two_link.xml > docs/figures/check.txt
"$bin" check models/three_link.xml > docs/figures/check_three_link.txt
"$bin" check models/puma560.xml > docs/figures/check_puma560.txt
# Wind-up: law (10) and configs/robust.toml over 30 s, free and with every motor limited to
# 1.2 × the largest torque the reference needs (80.3 and 24.7 N·m), applied in the engine.
for v in paper robust; do
  cfg=(); [ $v = robust ] && cfg=(--config configs/robust.toml)
  "$bin" run models/two_link.xml "${cfg[@]}" --duration 30 --no-plots --no-baseline \
    --out "docs/figures/windup/${v}_free" --force
  "$bin" run models/two_link.xml "${cfg[@]}" --duration 30 --no-plots --no-baseline \
    --set "scenario.actuator.torque_limit_nm=[96.4, 29.6]" \
    --out "docs/figures/windup/${v}_limited" --force
done
