#!/usr/bin/env bash
# Renders the README pictures of the bundled examples into examples/gallery/: with the built-in
# preview rasterizer (rest view on the left, what the observer sees on the right), and the same
# frames through Blender (Cycles, emission from _RGB_HDR), POV-Ray and pyvista.
set -euo pipefail
cd "$(dirname "$0")/.."
eval "$(scripts/setup.sh --env)"
cargo build --release --quiet
bin=target/release/relexport
out=examples/gallery
mkdir -p "$out"
# sheet SRC PREFIX DST LAST STEP COLS: frames 0, STEP, … LAST of SRC/PREFIX_NNNNN.png as a
# contact sheet of COLS columns, each tile labelled with its frame.
sheet() {
  "$RELEXPORT_PYTHON" - "$@" <<'PY'
import sys
from PIL import Image, ImageDraw
src, prefix, dst = sys.argv[1:4]
last, step, cols = (int(a) for a in sys.argv[4:7])
frames = list(range(0, last + 1, step))
tiles = [Image.open(f"{src}/{prefix}_{k:05}.png").convert("RGB") for k in frames]
w, h = tiles[0].size
sheet = Image.new("RGB", (cols * (w + 4), ((len(tiles) + cols - 1) // cols) * (h + 4)), (40, 40, 40))
for i, (k, t) in enumerate(zip(frames, tiles)):
    ImageDraw.Draw(t).text((3, 2), str(k), fill=(200, 200, 200))
    sheet.paste(t, ((i % cols) * (w + 4), (i // cols) * (h + 4)))
sheet.save(dst)
PY
}
"$bin" preview examples/plate4_city.toml      --frame 80  --side-by-side --size 480x270 -o "$out/plate4_city.png" --quiet
"$bin" preview examples/plate2_two_ships.toml --frame 220 --side-by-side --size 480x270 -o "$out/plate2_two_ships.png" --quiet
"$bin" preview examples/plate6_board.toml     --frame 60  --side-by-side --size 480x270 -o "$out/plate6_board.png" --quiet
"$bin" preview examples/terrell_cube.toml     --frame 40  --side-by-side --size 480x270 -o "$out/terrell_cube.png" --quiet
"$bin" preview examples/penrose_sphere.toml   --frame 30  --side-by-side --size 480x270 -o "$out/penrose_sphere.png" --quiet
"$bin" preview examples/lamp_row.toml        --frame 80  --side-by-side --size 480x270 -o "$out/lamp_row.png" --quiet
"$bin" preview examples/rocket.toml           --frame 60  --side-by-side --size 480x270 -o "$out/rocket.png" --quiet
"$bin" preview examples/clock_flyby.toml      --frame 62  --side-by-side --size 480x270 -o "$out/clock_flyby.png" --quiet
"$bin" preview examples/betts_rotating_clock.toml --frame 40 --side-by-side --size 480x270 -o "$out/betts_rotating_clock.png" --quiet
"$bin" preview examples/braking_observer.toml --frame 10 --side-by-side --size 480x270 -o "$out/braking_observer.png" --quiet
"$bin" preview examples/spinning_planet.toml  --frame 45  --side-by-side --size 480x270 -o "$out/spinning_planet.png" --quiet
"$bin" preview examples/rolling_wheel.toml    --frame 6   --side-by-side --size 480x270 -o "$out/rolling_wheel.png" --quiet
"$bin" preview examples/wheel_street.toml     --frame 4   --side-by-side --size 480x270 -o "$out/wheel_street.png" --quiet
"$bin" preview examples/accelerating_wheel.toml --frame 40 --side-by-side --size 480x270 -o "$out/accelerating_wheel.png" --quiet
"$bin" preview examples/tumbling_cube.toml    --frame 60  --side-by-side --size 480x270 -o "$out/tumbling_cube.png" --quiet
"$bin" preview examples/pulsing_star.toml     --frame 16  --side-by-side --size 480x270 -o "$out/pulsing_star.png" --quiet
"$bin" preview examples/headlight_columns.toml --frame 45 --size 480x270 -o "$out/headlight_columns_preview.png" --quiet
"$bin" preview examples/city_sunlight.toml    --frame 40  --side-by-side --size 480x270 -o "$out/city_sunlight.png" --quiet
"$bin" trace examples/headlight_columns.toml  --frame 45 --size 480x270 -o "$out/headlight_columns_trace.png" --quiet
"$bin" preview examples/plate4_city.toml      --frames 0..160 --gif "$out/plate4_city.gif" --size 320x180 --quiet
"$bin" preview examples/braking_observer.toml --frames 0..59 --gif "$out/braking_observer.gif" --size 320x180 --quiet

# The same frames through Blender: export the one frame, import it headless, render with Cycles
# (the turning and shape-animated examples at the frames of their previews too).
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for spec in plate4_city:80 plate2_two_ships:220 plate6_board:60 terrell_cube:40 penrose_sphere:30 lamp_row:80 \
    rolling_wheel:6 spinning_planet:45 pulsing_star:16 wheel_street:4 headlight_columns:45; do
  name=${spec%%:*}; k=${spec##*:}
  "$bin" export "examples/$name.toml" -o "$tmp/$name" --frames "$k" --quiet
  PYTHONPATH=exporters/blender "$RELEXPORT_BLENDER_PYTHON" -m relexport_blender render "$tmp/$name" \
    --frame "$k" --size 480x270 --samples 32 --keep-hue -o "$out/blender_$name.png" >/dev/null 2>&1
  echo "gallery: $out/blender_$name.png"
done
# The turning examples through the reference tracer (not the pulsing star, which it does not
# follow), the frames of their previews.
for spec in rolling_wheel:6 spinning_planet:45 wheel_street:4; do
  name=${spec%%:*}; k=${spec##*:}
  "$bin" trace "examples/$name.toml" --frame "$k" --size 480x270 -o "$out/trace_$name.png" --quiet
done
# The pulsing star's beat as seen: every second frame, fast coming in, slow going away.
"$bin" preview examples/pulsing_star.toml --frames 0..80 --size 160x90 -o "$tmp/beat" --quiet
sheet "$tmp/beat" frame "$out/pulsing_star_beat.png" 80 2 9
echo "gallery: $out/pulsing_star_beat.png"
# The accelerating rocket through Blender with its emission blinking on its own clock: every
# fourth frame, the blinks stretching as the rocket's clock is seen ever slower.
"$bin" export examples/rocket.toml -o "$tmp/rocket-all" --bundle --quiet
PYTHONPATH=exporters/blender "$RELEXPORT_BLENDER_PYTHON" -m relexport_blender render "$tmp/rocket-all" \
  --frames 0..80 --blink 8 --size 128x72 --samples 8 -o "$tmp/rocket-blink" >/dev/null 2>&1
sheet "$tmp/rocket-blink" render "$out/blender_rocket_blink.png" 80 4 7
echo "gallery: $out/blender_rocket_blink.png"
# POV-Ray and pyvista, one frame each.
"$bin" export examples/plate6_board.toml -o "$tmp/pov" --frames 60 --format pov --quiet
(cd "$tmp/pov" && povray -D +W480 +H270 +O"$PWD/pov.png" frame_00060.pov >/dev/null 2>&1)
cp "$tmp/pov/pov.png" "$out/povray_plate6_board.png"
"$RELEXPORT_PYTHON" exporters/pyvista/relexport_pyvista.py render "$tmp/plate6_board/frame_00060.glb" \
  -o "$out/pyvista_plate6_board.png" --size 480x270
# The reference tracer beside the preview.
"$bin" trace examples/plate6_board.toml --frame 60 --size 480x270 -o "$tmp/trace.png" --quiet
"$bin" preview examples/plate6_board.toml --frame 60 --size 480x270 -o "$tmp/preview.png" --quiet
# Side by side: Blender | POV-Ray | pyvista.
"$RELEXPORT_PYTHON" - "$out" <<'PY'
import sys
from PIL import Image
out = sys.argv[1]
ims = [Image.open(f"{out}/{r}_plate6_board.png").convert("RGB") for r in ("blender", "povray", "pyvista")]
strip = Image.new("RGB", (sum(i.width for i in ims) + 8 * (len(ims) - 1), ims[0].height), (40, 40, 40))
x = 0
for im in ims:
    strip.paste(im, (x, 0))
    x += im.width + 8
strip.save(f"{out}/renderers_plate6_board.png")
PY
"$RELEXPORT_PYTHON" - "$tmp" "$out" <<'PY'
import sys
from PIL import Image
tmp, out = sys.argv[1], sys.argv[2]
a, b = Image.open(f"{tmp}/preview.png").convert("RGB"), Image.open(f"{tmp}/trace.png").convert("RGB")
pair = Image.new("RGB", (a.width + b.width + 8, a.height), (40, 40, 40))
pair.paste(a, (0, 0))
pair.paste(b, (a.width + 8, 0))
pair.save(f"{out}/trace_plate6_board.png")
PY
rm -f "$out/povray_plate6_board.png" "$out/pyvista_plate6_board.png"
ls -la "$out"
# Textured examples: the preview, the reference tracer and Blender (Cycles) on the same frame.
for spec in textured_globe:6 plate6_textured_board:48; do
  name=${spec%%:*}; k=${spec##*:}
  "$bin" preview "examples/$name.toml" --frame "$k" --size 480x270 -o "$out/${name}_preview.png" --quiet
  "$bin" trace "examples/$name.toml" --frame "$k" --size 480x270 -o "$out/${name}_trace.png" --quiet
  "$bin" export "examples/$name.toml" -o "$tmp/$name" --frames "$k" --quiet
  PYTHONPATH=exporters/blender "$RELEXPORT_BLENDER_PYTHON" -m relexport_blender render "$tmp/$name" \
    --frame "$k" --size 480x270 --samples 32 -o "$out/${name}_blender.png" >/dev/null 2>&1
  echo "gallery: $out/${name}_{preview,trace,blender}.png"
done
