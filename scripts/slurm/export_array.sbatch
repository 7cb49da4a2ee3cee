#!/usr/bin/env bash
# One shard of a relexport export per task of a Slurm job array.
#
#   RELEXPORT_SHARDS=8 sbatch --array=0-7 scripts/slurm/export_array.sbatch SCENE.toml OUT_DIR [export options]
#   RELEXPORT_SHARDS=8 sbatch --array=3,5 scripts/slurm/export_array.sbatch SCENE.toml OUT_DIR   # resubmit failed tasks
#
# The scene is split into RELEXPORT_SHARDS shards (scripts/slurm/submit.sh sets it), and task i
# exports shard i (`relexport shards SCENE --count N --index i`): the task id is the shard index
# whatever the array holds, so failed tasks are resubmitted by their ids. Each task exports into
# OUT_DIR with one worker thread per CPU Slurm gave it; shards merge into one sequence.json as
# their frames complete (under a lock; OUT_DIR may be on a file system that all nodes share).
# RELEXPORT names the binary (default: relexport on PATH).
#SBATCH --job-name=relexport-export
#SBATCH --cpus-per-task=2
#SBATCH --output=relexport-export-%A_%a.log
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: RELEXPORT_SHARDS=N sbatch --array=0-(N-1) scripts/slurm/export_array.sbatch SCENE.toml OUT_DIR [export options]" >&2
  exit 2
fi
scene=$1 out=$2
shift 2
bin=${RELEXPORT:-relexport}
: "${SLURM_ARRAY_TASK_ID:?not a Slurm array task (submit with sbatch --array)}"
count=${RELEXPORT_SHARDS:-}
if [ -z "$count" ]; then
  echo "export_array.sbatch: RELEXPORT_SHARDS is not set: give the number of shards the scene is split into (scripts/slurm/submit.sh sets it; to resubmit tasks 3 and 5 of 8: RELEXPORT_SHARDS=8 sbatch --array=3,5 ...)" >&2
  exit 2
fi
index=$SLURM_ARRAY_TASK_ID
range=$("$bin" shards "$scene" --count "$count" --index "$index")
echo "task $SLURM_ARRAY_TASK_ID: frames $range of $scene on $(hostname), ${SLURM_CPUS_PER_TASK:-1} CPU(s)"
exec "$bin" export "$scene" -o "$out" --frames "$range" --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet "$@"
