"""Draws examples/meshes/wheel.png (the path given), the paint of the textured wheel of
examples/wheel_street.toml over the texture coordinates scripts/example_meshes.py --textured gives
(the front side on the left, the back side beside it, the edge faces in a light grey strip on
the right): on each side a rim of 12
alternating white and red segments, so the turn can be followed, and six spokes each in its own
colour, on a grey hub. Needs Pillow."""
import colorsys
import math
import sys

from PIL import Image

side = 512
img = Image.new("RGB", (2 * side, side), (90, 90, 90))
px = img.load()
width = 2 * side
for j in range(side):
    for i in range(width):
        u = (i + 0.5) / width
        if u > 0.96:
            px[i, j] = (200, 200, 195)
            continue
        half = 0.45 if u < 0.5 else 0.95
        if u > half:
            continue
        x, y = 2 * (u - (half - 0.45)) / 0.45 - 1, 1 - 2 * (j + 0.5) / side
        r, a = math.hypot(x, y), math.atan2(y, x) % (2 * math.pi)
        if r > 0.84:
            px[i, j] = (235, 235, 225) if int(a / (2 * math.pi) * 12) % 2 == 0 else (200, 30, 30)
        elif r > 0.12:
            spoke = round(a / (2 * math.pi) * 6) % 6
            rgb = colorsys.hsv_to_rgb(spoke / 6, 0.8, 0.95)
            px[i, j] = tuple(round(255 * c) for c in rgb)
img.save(sys.argv[1])
