#!/usr/bin/env bash
# Runs every benchmark: the development-only `relexport-bench` (tests/bench: kernel against
# numpy, colour cost, effect cost, accuracy sweep against the reference tracer, rasterizer,
# scale, general world lines, whole export processes against writing the bytes and numpy, preview
# time-to-image against pyvista) against the release `relexport` binary, then the criterion
# micro-benchmarks. Results (CSV, report.md, charts) go to target/bench; copy the report into
# tests/bench/RESULTS.md when recording a run.
#
#   scripts/bench.sh [extra relexport-bench options, e.g. --repeats 3 --sections process]
set -euo pipefail
cd "$(dirname "$0")/.."
eval "$(scripts/setup.sh --env --bench)"
cargo build --release --quiet -p relexport-exporters -p relexport-bench
target/release/relexport-bench --relexport target/release/relexport \
  --python "$RELEXPORT_BENCH_PYTHON" --out target/bench "$@"
# Criterion micro-benchmarks of the inner loops (tests/bench/kernels.rs).
cargo bench --quiet -p relexport-bench --bench kernels -- --warm-up-time 1 --measurement-time 3
