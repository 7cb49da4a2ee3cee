#!/usr/bin/env bash
# Regenerates the golden images of tests/golden (160×90 previews and their coverage masks).
# Run it only after checking that a change of the pictures is intended; the test
# `golden_images_match` compares coverage exactly and colour within 1 LSB.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/relexport
g=tests/golden
render() { # scene frame name
  "$bin" preview "$1" --frame "$2" --size 160x90 -o "$g/$3.png" --coverage "$g/$3.coverage.png" --quiet
}
render "$g/static_cube.toml" 0 static_cube
render examples/penrose_sphere.toml 30 penrose_sphere
render examples/plate6_board.toml 60 plate6_board
ls -la "$g"
