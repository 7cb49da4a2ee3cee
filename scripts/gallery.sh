#!/usr/bin/env bash
# Renders the README pictures of the bundled examples with the built-in preview rasterizer
# (rest view on the left, what the observer sees on the right) into examples/gallery/.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/relexport
out=examples/gallery
mkdir -p "$out"
"$bin" preview examples/plate4_city.toml      --frame 80  --side-by-side --size 480x270 -o "$out/plate4_city.png" --quiet
"$bin" preview examples/plate2_two_ships.toml --frame 220 --side-by-side --size 480x270 -o "$out/plate2_two_ships.png" --quiet
"$bin" preview examples/plate6_board.toml     --frame 60  --side-by-side --size 480x270 -o "$out/plate6_board.png" --quiet
"$bin" preview examples/terrell_cube.toml     --frame 40  --side-by-side --size 480x270 -o "$out/terrell_cube.png" --quiet
"$bin" preview examples/penrose_sphere.toml   --frame 30  --side-by-side --size 480x270 -o "$out/penrose_sphere.png" --quiet
"$bin" preview examples/lamp_row.toml        --frame 80  --side-by-side --size 480x270 -o "$out/lamp_row.png" --quiet
"$bin" preview examples/plate4_city.toml      --frames 0..160 --gif "$out/plate4_city.gif" --size 320x180 --quiet
ls -la "$out"
