#!/usr/bin/env bash
# Installs what the tests need (scripts/setup.sh), then runs every test: formatting, clippy,
# rustdoc without warnings, ruff on the Python side, the Rust unit and doc tests and the
# integration-test binary (which drives the relexport binary, the Khronos glTF-Validator,
# POV-Ray, pyvista and Blender), and the Python unit tests of the renderer-side modules
# (tests/python, each with its own venv). Prints one summary line at the end, counting Rust and
# Python tests together.
set -euo pipefail
cd "$(dirname "$0")/.."

eval "$(scripts/setup.sh --env)"

status=0
step() {
  local name=$1; shift
  echo "== $name"
  if "$@"; then
    echo "== $name: ok"
  else
    echo "== $name: FAILED"
    status=1
  fi
}

step "cargo fmt" cargo fmt --all -- --check
step "cargo clippy" cargo clippy --workspace --all-targets --quiet -- -D warnings
step "cargo doc" env RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --quiet
step "ruff" "$RELEXPORT_RUFF" check --config scripts/ruff.toml --exclude target .
log=$(mktemp)
# Every test binary runs (no fail-fast) and cargo's own status counts, not tee's.
step "cargo test" bash -c "cargo test --workspace --no-fail-fast 2>&1 | tee '$log'; exit \${PIPESTATUS[0]}"

counts=$(awk '/^test result:/ { for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i } }
             END { printf "%d %d", p, f }' "$log")
passed=${counts% *}
failed=${counts#* }

# Python unit tests: "Ran N tests", then "OK" or "FAILED (failures=a, errors=b)", either with
# "skipped=c" (skipped tests are not counted as passed).
pytests() {
  local name=$1 python=$2 pattern=$3
  step "python $name" bash -c "'$python' -m unittest discover -s tests/python -p '$pattern' -v 2>&1 | tee '$log'; exit \${PIPESTATUS[0]}"
  local nums
  nums=$(awk '/^Ran [0-9]+ test/ { ran = $2 }
              /^(OK|FAILED)/ { n = split($0, kv, /[(), ]+/); for (i = 1; i <= n; i++) {
                  split(kv[i], p, "="); if (p[1] == "failures" || p[1] == "errors") bad += p[2];
                  if (p[1] == "skipped") skip += p[2] } }
              END { printf "%d %d %d", ran, bad, skip }' "$log")
  read -r ran bad skip <<<"$nums"
  # A run that never reached its verdict (Python missing, a crash) counts as one failure.
  if [ "$bad" -eq 0 ] && ! grep -q '^OK' "$log"; then bad=1; fi
  passed=$((passed + ran - bad - skip))
  failed=$((failed + bad))
}
pytests "relexport_blender" "$RELEXPORT_BLENDER_PYTHON" "test_blender*.py"
pytests "relexport_pyvista" "$RELEXPORT_PYTHON" "test_pyvista*.py"
rm -f "$log"
echo
echo "summary: $passed passed, $failed failed"
if [ "$failed" -gt 0 ]; then status=1; fi
exit $status
