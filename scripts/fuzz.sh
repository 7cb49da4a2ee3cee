#!/usr/bin/env bash
# Longer fuzzing than the test command's fixed budget: generated scenes and byte-mutated scene
# and mesh files through the real loader and exporter (tests/fuzz.rs), from a new seed.
#
#   scripts/fuzz.sh [CASES_PER_KIND] [SEED]      # defaults: 5000, the current time
#
# A failing input is kept in target/fuzz-failures/KIND-SEED-CASE/; copy its files into
# tests/fuzz/regressions/ (a NAME.toml scene, and the mesh file it names) so that every test run
# repeats it.
set -euo pipefail
cd "$(dirname "$0")/.."
cases=${1:-5000}
seed=${2:-$(date +%s)}
echo "fuzz: $cases cases per kind from seed $seed"
RELEXPORT_FUZZ_CASES=$cases RELEXPORT_FUZZ_SEED=$seed \
  cargo test --release -p relexport-exporters --test integration -- fuzz:: --test-threads 2
