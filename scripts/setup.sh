#!/usr/bin/env bash
# Installs what the tests need on a fresh machine, idempotently; quick on a warm one.
#
#   scripts/setup.sh                  # install (or reuse) what the tests need
#   eval "$(scripts/setup.sh --env)"  # ... and print the environment the tests read
#   scripts/setup.sh --bench          # ... and print the bench peers' Python too
#
# Everything big is kept in a cache folder reused when present:
#   ${RELEXPORT_CACHE:-$HOME/.cache/relexport}
#     node/node_modules/gltf-validator   Khronos glTF-Validator (npm, pinned)
#   and from Debian (when missing): povray, nodejs, npm
#     venv-py/                           Python venv with numpy and pyvista (the pyvista renderer's tests
#                                        and the bench peers)
set -euo pipefail

GLTF_VALIDATOR_VERSION="2.0.0-dev.3.10"
CACHE="${RELEXPORT_CACHE:-$HOME/.cache/relexport}"
NUMPY_VERSION="2.2.6"
PYVISTA_VERSION="0.46.5"
print_env=0
bench=0
for arg in "$@"; do
  case "$arg" in
    --env) print_env=1 ;;
    --bench) bench=1 ;;
    *) echo "setup: unknown option $arg (use --env, --bench)" >&2; exit 2 ;;
  esac
done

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

# POV-Ray (Debian package) for the POV-Ray export tests.
command -v povray >/dev/null || apt_install povray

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

# Python with numpy and pyvista: the pyvista renderer (exporters/pyvista) and the bench peers.
venv="$CACHE/venv-py"
if ! "$venv/bin/python" -c "import numpy, pyvista; assert numpy.__version__ == '$NUMPY_VERSION' and pyvista.__version__ == '$PYVISTA_VERSION'" 2>/dev/null; then
  log "creating $venv with numpy $NUMPY_VERSION and pyvista $PYVISTA_VERSION"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check "numpy==$NUMPY_VERSION" "pyvista==$PYVISTA_VERSION"
fi

if [ "$print_env" -eq 1 ]; then
  echo "export RELEXPORT_NODE_MODULES='$CACHE/node/node_modules'"
  echo "export RELEXPORT_PYTHON='$CACHE/venv-py/bin/python'"
  [ "$bench" -eq 1 ] && echo "export RELEXPORT_BENCH_PYTHON='$CACHE/venv-py/bin/python'"
fi
log "ready (cache: $CACHE)"
