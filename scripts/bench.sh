#!/usr/bin/env bash
# Runs every benchmark: `relexport bench` (kernel against numpy, colour cost, effect cost) in a
# release build. Results (CSV, report.md) go to target/bench; copy the report into
# tests/bench/RESULTS.md when recording a run.
#
#   scripts/bench.sh [extra relexport bench options, e.g. --repeats 3]
set -euo pipefail
cd "$(dirname "$0")/.."
eval "$(scripts/setup.sh --env --bench)"
cargo build --release --quiet
target/release/relexport bench --python "$RELEXPORT_BENCH_PYTHON" --out target/bench "$@"
