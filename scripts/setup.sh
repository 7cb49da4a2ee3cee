#!/usr/bin/env bash
# Installs what the tests need on a fresh machine, idempotently; quick on a warm one.
#
#   scripts/setup.sh            # install (or reuse) everything
#   eval "$(scripts/setup.sh --env)"   # also print the environment the tests read
#
# Everything big is kept in a cache folder reused when present:
#   ${RELEXPORT_CACHE:-$HOME/.cache/relexport}
#     node/node_modules/gltf-validator   Khronos glTF-Validator (npm, pinned)
set -euo pipefail

GLTF_VALIDATOR_VERSION="2.0.0-dev.3.10"
CACHE="${RELEXPORT_CACHE:-$HOME/.cache/relexport}"
print_env=0
[ "${1:-}" = "--env" ] && print_env=1

log() { echo "setup: $*" >&2; }

apt_install() {
  # apt_install PACKAGE... — installs Debian packages that are missing (needs root).
  local missing=()
  for p in "$@"; do
    dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  log "installing Debian packages: ${missing[*]}"
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${missing[@]}" >/dev/null
}

# Rust: the machine's toolchain; fmt and clippy are part of the test run.
command -v cargo >/dev/null || { echo "setup: cargo not found: install Rust (rustup) first" >&2; exit 1; }

# Node.js for the glTF validator.
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  apt_install nodejs npm
fi

mkdir -p "$CACHE/node"
if [ ! -f "$CACHE/node/node_modules/gltf-validator/package.json" ] ||
   ! grep -q "\"version\": \"$GLTF_VALIDATOR_VERSION\"" "$CACHE/node/node_modules/gltf-validator/package.json"; then
  log "installing gltf-validator@$GLTF_VALIDATOR_VERSION into $CACHE/node"
  (cd "$CACHE/node" && npm install --silent --no-audit --no-fund --no-save "gltf-validator@$GLTF_VALIDATOR_VERSION" >/dev/null)
fi

if [ "$print_env" -eq 1 ]; then
  echo "export RELEXPORT_NODE_MODULES='$CACHE/node/node_modules'"
fi
log "ready (cache: $CACHE)"
