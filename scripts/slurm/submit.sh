#!/usr/bin/env bash
# Submits a relexport export as a Slurm job array of N shards and, after it, the job that
# verifies the folder. Prints the two job ids.
#
#   scripts/slurm/submit.sh SCENE.toml OUT_DIR N [export options]
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: scripts/slurm/submit.sh SCENE.toml OUT_DIR N [export options]" >&2
  exit 2
fi
scene=$1 out=$2 n=$3
shift 3
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
bin=${RELEXPORT:-relexport}
"$bin" shards "$scene" --count "$n" >/dev/null # a bad scene or N fails here, before anything is queued
# The shard count travels with the job: a task resubmitted alone still exports its own shard.
array=$(sbatch --parsable --export="ALL,RELEXPORT_SHARDS=$n" --array="0-$((n - 1))" \
  "$here/export_array.sbatch" "$scene" "$out" "$@")
verify=$(sbatch --parsable --dependency="afterok:${array%%;*}" "$here/verify.sbatch" "$out")
echo "export array: job $array ($n shards); verify: job $verify (after the array succeeds)"
echo "to resubmit failed tasks, e.g. 3 and 5: RELEXPORT_SHARDS=$n sbatch --array=3,5 $here/export_array.sbatch $scene $out $*"
