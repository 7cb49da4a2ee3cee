#!/usr/bin/env bash
# Installs what the tests need (scripts/setup.sh), then runs every test: formatting, clippy,
# the Rust unit tests and the integration-test binary (which drives the relexport binary and
# the Khronos glTF-Validator). Prints one summary line at the end.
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
log=$(mktemp)
step "cargo test" bash -c "cargo test --workspace 2>&1 | tee '$log'"

counts=$(awk '/^test result:/ { for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i } }
             END { printf "%d %d", p, f }' "$log")
passed=${counts% *}
failed=${counts#* }
rm -f "$log"
echo
echo "summary: $passed passed, $failed failed"
exit $status
