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
#   and from Debian (when missing): povray, nodejs, npm, slurm-wlm, munge
#     venv-py/                           Python venv with numpy, pyvista, imageio+ffmpeg (the pyvista renderer
#                                        and its tests, and the bench peers)
#     venv-bpy/                          Python 3.11 venv with Blender as a module (bpy 4.5 LTS, numpy<2),
#                                        for exporters/blender
#     venv-lint/                         Python venv with ruff, the linter of every Python file
#     taplo/                             @taplo/cli, the TOML checker editors use (scene schema tests)
#     wheels/                            the tomli-w wheel the Blender extension carries
set -euo pipefail

GLTF_VALIDATOR_VERSION="2.0.0-dev.3.10"
CACHE="${RELEXPORT_CACHE:-$HOME/.cache/relexport}"
NUMPY_VERSION="2.2.6"
PYVISTA_VERSION="0.46.5"
IMAGEIO_VERSION="2.37.0"
IMAGEIO_FFMPEG_VERSION="0.6.0"
BPY_VERSION="4.5.15"
BPY_NUMPY_VERSION="1.26.4"
RUFF_VERSION="0.17.7"
JSONSCHEMA_VERSION="4.23.0"
TAPLO_VERSION="0.7.0"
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

# Slurm and munge (Debian packages) for the cluster test (tests/slurm.rs runs its own one-node
# Slurm with them).
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  apt_install slurm-wlm munge
fi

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

# taplo, the TOML toolkit editors use for `#:schema` lines: the tests check scene files against
# relexport's schema with it (a folder of its own: npm --no-save prunes what it did not install).
if [ ! -f "$CACHE/taplo/node_modules/@taplo/cli/package.json" ] ||
   ! grep -q "\"version\": \"$TAPLO_VERSION\"" "$CACHE/taplo/node_modules/@taplo/cli/package.json"; then
  log "installing @taplo/cli@$TAPLO_VERSION into $CACHE/taplo"
  mkdir -p "$CACHE/taplo"
  (cd "$CACHE/taplo" && npm install --silent --no-audit --no-fund --no-save "@taplo/cli@$TAPLO_VERSION" >/dev/null)
fi

# Python with numpy and pyvista: the pyvista renderer (exporters/pyvista) and the bench peers.
venv="$CACHE/venv-py"
if ! "$venv/bin/python" -c "import numpy, pyvista, imageio, imageio_ffmpeg; assert numpy.__version__ == '$NUMPY_VERSION' and pyvista.__version__ == '$PYVISTA_VERSION' and imageio.__version__ == '$IMAGEIO_VERSION' and imageio_ffmpeg.__version__ == '$IMAGEIO_FFMPEG_VERSION'" 2>/dev/null; then
  log "making $venv with numpy $NUMPY_VERSION, pyvista $PYVISTA_VERSION, imageio $IMAGEIO_VERSION (+ ffmpeg $IMAGEIO_FFMPEG_VERSION)"
  [ -x "$venv/bin/pip" ] || python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check "numpy==$NUMPY_VERSION" "pyvista==$PYVISTA_VERSION" \
    "imageio==$IMAGEIO_VERSION" "imageio-ffmpeg==$IMAGEIO_FFMPEG_VERSION"
fi

# Blender as a Python module: bpy 4.5 LTS needs exactly CPython 3.11 and numpy < 2, so it gets
# its own venv.
bvenv="$CACHE/venv-bpy"
if ! "$bvenv/bin/python" -c "import numpy, importlib.metadata as m; assert m.version('bpy') == '$BPY_VERSION' and numpy.__version__ == '$BPY_NUMPY_VERSION'" 2>/dev/null; then
  py311=""
  for c in python3.11 python3; do
    if command -v "$c" >/dev/null && "$c" -c 'import sys; assert sys.version_info[:2] == (3, 11)' 2>/dev/null; then
      py311=$c; break
    fi
  done
  [ -n "$py311" ] || { echo "setup: bpy $BPY_VERSION needs CPython 3.11, not found" >&2; exit 1; }
  log "creating $bvenv with bpy $BPY_VERSION and numpy $BPY_NUMPY_VERSION"
  rm -rf "$bvenv"
  "$py311" -m venv "$bvenv"
  "$bvenv/bin/pip" install --quiet --disable-pip-version-check "bpy==$BPY_VERSION" "numpy==$BPY_NUMPY_VERSION"
fi
# The add-on writes scene files with tomli-w (the TOML writer beside tomllib); the extension zip
# carries its wheel (the version its manifest names), and the venv has it for running from
# source; jsonschema checks the scene schema against the bundled examples in the Python tests.
TOMLI_W_VERSION=$(sed -n 's/.*tomli_w-\([0-9.]*\)-py3-none-any\.whl.*/\1/p' \
  "$(dirname "$0")/../exporters/blender/relexport_blender/blender_manifest.toml")
[ -n "$TOMLI_W_VERSION" ] || { echo "setup: the add-on manifest names no tomli_w wheel" >&2; exit 1; }
if ! "$bvenv/bin/python" -c "import importlib.metadata as m; assert m.version('tomli-w') == '$TOMLI_W_VERSION' and m.version('jsonschema') == '$JSONSCHEMA_VERSION'" 2>/dev/null; then
  log "adding tomli-w $TOMLI_W_VERSION and jsonschema $JSONSCHEMA_VERSION to $bvenv"
  "$bvenv/bin/pip" install --quiet --disable-pip-version-check "tomli-w==$TOMLI_W_VERSION" "jsonschema==$JSONSCHEMA_VERSION"
fi
wheel="$CACHE/wheels/tomli_w-$TOMLI_W_VERSION-py3-none-any.whl"
if [ ! -f "$wheel" ]; then
  log "fetching $(basename "$wheel") for the extension zip"
  "$bvenv/bin/pip" download --quiet --disable-pip-version-check --no-deps --only-binary=:all: \
    -d "$CACHE/wheels" "tomli-w==$TOMLI_W_VERSION"
fi

# ruff, the Python linter (scripts/ruff.toml), in a venv of its own.
lvenv="$CACHE/venv-lint"
if [ "$("$lvenv/bin/ruff" --version 2>/dev/null)" != "ruff $RUFF_VERSION" ]; then
  log "making $lvenv with ruff $RUFF_VERSION"
  [ -x "$lvenv/bin/pip" ] || python3 -m venv "$lvenv"
  "$lvenv/bin/pip" install --quiet --disable-pip-version-check "ruff==$RUFF_VERSION"
fi

if [ "$print_env" -eq 1 ]; then
  echo "export RELEXPORT_NODE_MODULES='$CACHE/node/node_modules'"
  echo "export RELEXPORT_PYTHON='$CACHE/venv-py/bin/python'"
  echo "export RELEXPORT_BLENDER_PYTHON='$CACHE/venv-bpy/bin/python'"
  echo "export RELEXPORT_RUFF='$CACHE/venv-lint/bin/ruff'"
  echo "export RELEXPORT_WHEELS='$CACHE/wheels'"
  echo "export RELEXPORT_TAPLO='$CACHE/taplo/node_modules/.bin/taplo'"
  [ "$bench" -eq 1 ] && echo "export RELEXPORT_BENCH_PYTHON='$CACHE/venv-py/bin/python'"
fi
log "ready (cache: $CACHE)"
