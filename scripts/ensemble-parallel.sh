#!/usr/bin/env bash
# An `rbsm ensemble` split into shards run by GNU parallel, on this machine or on several hosts,
# then merged into the folder one process over all seeds writes (ensemble.csv identical, bit
# for bit).
#
# usage: scripts/ensemble-parallel.sh CASE.toml SEEDS SHARDS OUT [-- PARALLEL_OPTIONS...]
#
#   CASE.toml  the case file                       SEEDS   A..B, both included (e.g. 1..100)
#   SHARDS     number of shards (one rbsm process each)
#   OUT        folder: OUT/shards/K (shard K of SHARDS) and OUT/merged (the merged ensemble)
#   PARALLEL_OPTIONS  passed to GNU parallel, e.g. `--jobs 2` (shards at once on this machine)
#              or `--sshlogin 4/host1,4/host2` (4 shards at once on each of two hosts)
#
# Environment: RBSM (the rbsm binary; default `rbsm` on PATH), RBSM_JOBS (threads per shard;
# default 1, so that parallel's --jobs is the number of busy cores).
#
# Several hosts (--sshlogin) need the rbsm binary, the case file and OUT at the same paths on
# every host (a shared file system), as on most clusters. Without one, add GNU parallel's
# `--basefile CASE.toml --return OUT/shards/{} --cleanup` and give relative paths.
set -euo pipefail

if [ $# -lt 4 ]; then
    sed -n '6,20p' "$0" >&2
    exit 2
fi
case_file=$1 seeds=$2 shards=$3 out=$4
shift 4
if [ "${1:-}" = "--" ]; then shift; fi
rbsm=${RBSM:-rbsm}
jobs=${RBSM_JOBS:-1}
case $shards in
    '' | *[!0-9]* | 0) echo "ensemble-parallel.sh: SHARDS must be a positive integer, not \`$shards\`" >&2; exit 2 ;;
esac
command -v parallel >/dev/null || { echo "ensemble-parallel.sh: GNU parallel is not installed (Debian: apt-get install parallel)" >&2; exit 2; }

mkdir -p "$out/shards"
# --halt now,fail=1: the first failing shard stops the others (its error is on stderr).
seq 0 $((shards - 1)) | parallel --halt now,fail=1 "$@" \
    "$rbsm" ensemble "$case_file" --seeds "$seeds" --shard "{}/$shards" --jobs "$jobs" --quiet \
    --out "$out/shards/{}"
"$rbsm" merge "$out"/shards/* --out "$out/merged"
