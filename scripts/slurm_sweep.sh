#!/usr/bin/env bash
# A sweep split over a Slurm job array: task K of N runs shard K/N of the points into one
# shared sweep folder; a last job, run after the array, merges the shards' tables into the
# sweep.csv (and heat map) one machine would have written.
#
#   sbatch --array=1-8 scripts/slurm_sweep.sh            # the shards (8 here)
#   sbatch --dependency=afterok:<array job id> --export=ALL,MERGE=1 scripts/slurm_sweep.sh
#
# Edit SWEEP below (everything after `smfel sweep`, except --shard); OUT must be on a file
# system every node sees. Each array task uses the cores Slurm gives it (rayon sizes its pool
# from them; set --cpus-per-task). Without Slurm, the same with GNU parallel:
#   parallel smfel sweep $SWEEP --shard {}/8 ::: $(seq 8) && smfel sweep merge OUT/shard-*-of-8 --out OUT
#SBATCH --job-name=smfel-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
cd "${SLURM_SUBMIT_DIR:-$(dirname "$0")/..}"

BIN=${BIN:-target/release/smfel}
OUT=${OUT:-out/cluster_sweep}
SWEEP=(models/two_link.xml --param nn.alpha --values 25,100,300,1000
       --param nn.hidden --values 5,50,200 --seeds 1..5 --duration 4 --out "$OUT")

if [ "${MERGE:-0}" = 1 ]; then
  # The array's size: from Slurm when it tells, else every shard folder present.
  n=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:-}}
  if [ -z "$n" ]; then
    first=$(ls -d "$OUT"/shard-*-of-* | head -1)
    n=${first##*-of-}
  fi
  exec "$BIN" sweep merge "$OUT"/shard-*-of-"$n" --out "$OUT"
fi

: "${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=1-N), or set SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT}"
: "${SLURM_ARRAY_TASK_COUNT:?set SLURM_ARRAY_TASK_COUNT (Slurm sets it for --array=1-N)}"
exec "$BIN" sweep "${SWEEP[@]}" --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT"
