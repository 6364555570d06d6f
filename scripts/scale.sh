#!/usr/bin/env bash
# The numbers of docs/performance.md, "Performance and scale", into docs/figures/scale/:
#   bench.txt, bench.json   smfel bench (the paper arm, 3- and 6-joint arms, mujoco-testspeed)
#   wall.txt                a whole 600 s run (no baseline, no figures; with figures) next to
#                           mujoco-testspeed for the same number of steps, interleaved, medians
#   rss.txt                 peak RSS of 10 s and 600 s runs and of a 200-point sweep
#   cores.txt               one sweep on 1 core and on 2 cores (RAYON_NUM_THREADS)
# Needs a release build with the arrow feature and mujoco-testspeed (libmujoco-samples).
# SKIP_BENCH=1, SKIP_WALL=1, SKIP_RSS=1 leave those parts (and their files) out.
# Timings on a busy machine are noisy: the ratios within one run of this script are what count.
set -euo pipefail
# Published numbers never come from short runs: SMFEL_DURATION (docs/commands.md) is for quick checks.
unset SMFEL_DURATION
cd "$(dirname "$0")/.."
scripts/setup.sh --bench
cargo build --release --features arrow >/dev/null
bin=target/release/smfel
fig=docs/figures/scale
mkdir -p "$fig"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
reps=${REPS:-3}

[ "${SKIP_BENCH:-0}" = 1 ] || "$bin" bench --reps "${BENCH_REPS:-7}" --duration "${BENCH_S:-10}" --out "$fig" >"$fig/bench.txt"

median() { sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
secs() { /usr/bin/time -f %e "$@" 2>&1 >/dev/null | tail -1; }

# A whole run of 600 s against mujoco-testspeed for the same 600 000 steps, interleaved: with
# the default CSV, every 10th row, the Arrow log, no log, and no log but the figures.
if [ "${SKIP_WALL:-0}" != 1 ]; then
cases=(csv every10 arrow none none_figures)
args_csv=(); args_every10=(--log-every 10); args_arrow=(--log-format arrow)
args_none=(--log-format none); args_none_figures=(--log-format none)
: >"$tmp/ts"
for c in "${cases[@]}"; do : >"$tmp/$c"; done
for _ in $(seq "$reps"); do
  mujoco-testspeed models/two_link.xml 600000 1 0 | awk '/Simulation time/ {print $4}' >>"$tmp/ts"
  for c in "${cases[@]}"; do
    var="args_$c[@]"
    plots=(--no-plots)
    [ "$c" = none_figures ] && plots=()
    secs "$bin" run --duration 600 --no-baseline "${plots[@]}" "${!var}" --force --out "$tmp/r_$c" >>"$tmp/$c"
  done
done
ts=$(median <"$tmp/ts")
{
  echo "600 s on models/two_link.xml (600000 steps), median of $reps interleaved repetitions"
  echo "mujoco-testspeed simulation time: $ts s"
  for c in "${cases[@]}"; do
    t=$(median <"$tmp/$c")
    awk -v c="$c" -v t="$t" -v b="$ts" 'BEGIN {
      printf "smfel run --duration 600 --no-baseline, log %s: %s s wall, %.3f x testspeed\n", c, t, t / b }'
  done
  awk -v a="$(median <"$tmp/none")" -v c="$(median <"$tmp/none_figures")" 'BEGIN {
    printf "figures add (log none): %.1f %%\n", 100 * (c - a) / a }'
} >"$fig/wall.txt"
fi

# Peak RSS (kB, /usr/bin/time -v "Maximum resident set size").
if [ "${SKIP_RSS:-0}" != 1 ]; then
rss() { /usr/bin/time -v "$@" 2>&1 >/dev/null | awk '/Maximum resident/ {print $6}'; }
{
  echo "peak RSS (kB) of whole processes on models/two_link.xml"
  echo "run 10 s (figures, baseline): $(rss "$bin" run --duration 10 --force --out "$tmp/a")"
  echo "run 600 s (figures, baseline): $(rss "$bin" run --duration 600 --force --out "$tmp/b")"
  echo "run 600 s, --log-format arrow: $(rss "$bin" run --duration 600 --log-format arrow --force --out "$tmp/c")"
  echo "sweep of 200 points (nn.alpha x 40, seeds 1..5, 4 s each): $(rss "$bin" sweep \
    --param nn.alpha --values "$(seq -s, 20 20 800)" --seeds 1..5 --duration 4 --force --out "$tmp/s")"
} >"$fig/rss.txt"
fi

# One sweep on one core and on two, with short (4 s) and long (20 s) points: each point's
# start-up (model, folder, summary) weighs more in the short ones.
{
  for d in 4 20; do
    : >"$tmp/c1"; : >"$tmp/c2"
    sweep=(sweep --param nn.alpha --values 25,50,100,200,300,500,700,1000 --seeds 1..2 --duration "$d" --force)
    for _ in $(seq "$reps"); do
      RAYON_NUM_THREADS=1 secs "$bin" "${sweep[@]}" --out "$tmp/s1" >>"$tmp/c1"
      RAYON_NUM_THREADS=2 secs "$bin" "${sweep[@]}" --out "$tmp/s2" >>"$tmp/c2"
    done
    c1=$(median <"$tmp/c1"); c2=$(median <"$tmp/c2")
    echo "16-point sweep (nn.alpha x 8, seeds 1..2, $d s), median of $reps interleaved repetitions"
    echo "1 core: $c1 s; 2 cores: $c2 s"
    awk -v a="$c1" -v b="$c2" 'BEGIN { printf "speed-up: %.2f\n", a / b }'
  done
  echo "cores on this machine: $(nproc)"
} >"$fig/cores.txt"
cat "$fig"/bench.txt "$fig"/wall.txt "$fig"/rss.txt "$fig"/cores.txt
