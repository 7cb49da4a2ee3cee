#!/usr/bin/env bash
# The job after a relexport export array: checks that the folder lists every frame and that
# every file is complete, then, when the Khronos glTF-Validator is installed (RELEXPORT_NODE_MODULES,
# as scripts/setup.sh makes it), validates every .glb; optionally renders the frames with Blender.
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID scripts/slurm/verify.sbatch OUT_DIR [--render OUT.mp4|DIR]
#
# RELEXPORT names the binary (default: relexport on PATH); RELEXPORT_BLENDER_PYTHON the Python
# with bpy for --render (default: python3).
#SBATCH --job-name=relexport-verify
#SBATCH --cpus-per-task=1
#SBATCH --output=relexport-verify-%j.log
set -euo pipefail
if [ $# -lt 1 ]; then
  echo "usage: sbatch --dependency=afterok:JOB scripts/slurm/verify.sbatch OUT_DIR [--render OUTPUT]" >&2
  exit 2
fi
out=$1
shift
bin=${RELEXPORT:-relexport}
"$bin" verify "$out"
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# sbatch runs a copy of this script; SLURM_SUBMIT_DIR is where it was submitted from.
repo=${RELEXPORT_REPO:-${SLURM_SUBMIT_DIR:-$here/../..}}
if [ -n "${RELEXPORT_NODE_MODULES:-}" ] && [ -f "$repo/scripts/validate_gltf.mjs" ]; then
  node "$repo/scripts/validate_gltf.mjs" "$out"/*.glb
fi
if [ "${1:-}" = "--render" ]; then
  PYTHONPATH="$repo/exporters/blender${PYTHONPATH:+:$PYTHONPATH}" \
    "${RELEXPORT_BLENDER_PYTHON:-python3}" -m relexport_blender render "$out" -o "$2"
fi
