#!/usr/bin/env bash
# One shard of a relexport export per task of a Slurm job array.
#
#   sbatch --array=0-7 scripts/slurm/export_array.sbatch SCENE.toml OUT_DIR [export options]
#
# Task i of an array of N tasks exports shard i of N (`relexport shards SCENE --count N
# --index i`) into OUT_DIR with one worker thread per CPU Slurm gave the task. Shards merge into
# one sequence.json as their frames complete (under a lock; OUT_DIR may be on a file system that
# all nodes share). Re-running a failed task completes the folder. RELEXPORT names the binary
# (default: relexport on PATH).
#SBATCH --job-name=relexport-export
#SBATCH --cpus-per-task=2
#SBATCH --output=relexport-export-%A_%a.log
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: sbatch --array=0-N scripts/slurm/export_array.sbatch SCENE.toml OUT_DIR [export options]" >&2
  exit 2
fi
scene=$1 out=$2
shift 2
bin=${RELEXPORT:-relexport}
: "${SLURM_ARRAY_TASK_ID:?not a Slurm array task (submit with sbatch --array)}"
count=${SLURM_ARRAY_TASK_COUNT:?}
index=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))
range=$("$bin" shards "$scene" --count "$count" --index "$index")
echo "task $SLURM_ARRAY_TASK_ID: frames $range of $scene on $(hostname), ${SLURM_CPUS_PER_TASK:-1} CPU(s)"
exec "$bin" export "$scene" -o "$out" --frames "$range" --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet "$@"
