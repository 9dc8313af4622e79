#!/usr/bin/env bash
# An `rbsm ensemble` on a Slurm cluster: a job array with one shard per array task, then a
# merge job that starts when every task has succeeded (ensemble.csv identical, bit for bit, to
# one process over all seeds).
#
# usage: scripts/ensemble-slurm.sh CASE.toml SEEDS SHARDS OUT [SBATCH_OPTIONS...]
#
#   CASE.toml  the case file                       SEEDS   A..B, both included (e.g. 1..100)
#   SHARDS     number of shards = array tasks      OUT     OUT/shards/K and OUT/merged
#   SBATCH_OPTIONS  passed to both sbatch calls, e.g. `--partition=short --time=00:10:00`
#              (each task gets --cpus-per-task=RBSM_JOBS)
#
# Environment: RBSM (the rbsm binary, on a file system the compute nodes see; default `rbsm`),
# RBSM_JOBS (threads per shard; default 1). Paths must be visible from the compute nodes.
# Prints the two job ids; `squeue -u $USER` follows them, OUT/slurm-*.out holds their output.
set -euo pipefail

if [ $# -lt 4 ]; then
    sed -n '6,17p' "$0" >&2
    exit 2
fi
case_file=$1 seeds=$2 shards=$3 out=$4
shift 4
rbsm=${RBSM:-rbsm}
jobs=${RBSM_JOBS:-1}
case $shards in
    '' | *[!0-9]* | 0) echo "ensemble-slurm.sh: SHARDS must be a positive integer, not \`$shards\`" >&2; exit 2 ;;
esac
mkdir -p "$out/shards"
q() { printf '%q' "$1"; }

array=$(sbatch --parsable --job-name=rbsm-ensemble --array="0-$((shards - 1))" \
    --cpus-per-task="$jobs" --output="$out/slurm-%A_%a.out" "$@" \
    --wrap "$(q "$rbsm") ensemble $(q "$case_file") --seeds $(q "$seeds") --shard \"\$SLURM_ARRAY_TASK_ID/$shards\" --jobs $jobs --quiet --out $(q "$out/shards")/\"\$SLURM_ARRAY_TASK_ID\"")
array=${array%%;*}
merge=$(sbatch --parsable --job-name=rbsm-merge --dependency="afterok:$array" \
    --output="$out/slurm-merge-%j.out" "$@" \
    --wrap "$(q "$rbsm") merge $(q "$out/shards")/* --out $(q "$out/merged")")
echo "shards: job array $array (${shards} tasks); merge: job ${merge%%;*} after all succeed"
echo "result: $out/merged/ensemble.csv"
