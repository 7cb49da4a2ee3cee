"""Writes the pulsing star of examples/pulsing_star.toml as a .glb (the path given, normally
examples/meshes/pulsing_star.glb): a UV sphere of radius 1 (24 rings, 48 segments) with one morph
target that moves every vertex 0.3 outwards, and a LINEAR weights animation keyed every 0.25 s
over 0..60 s: w(τ) = (1 − cos(2πτ/4))/2, one beat per 4 units of the star's own time."""
import importlib.util
import math
import sys
from pathlib import Path

out = sys.argv[1]
rings, segments, swell = 24, 48, 0.3
verts = [(0.0, 1.0, 0.0)]
for i in range(1, rings):
    theta = math.pi * i / rings
    for j in range(segments):
        phi = 2 * math.pi * j / segments
        verts.append((math.sin(theta) * math.cos(phi), math.cos(theta),
                      -math.sin(theta) * math.sin(phi)))
verts.append((0.0, -1.0, 0.0))
tris = []
for j in range(segments):
    tris.append((0, 1 + j, 1 + (j + 1) % segments))
for i in range(rings - 2):
    a, b = 1 + i * segments, 1 + (i + 1) * segments
    for j in range(segments):
        k = (j + 1) % segments
        tris += [(a + j, b + j, b + k), (a + j, b + k, a + k)]
last, bottom = 1 + (rings - 2) * segments, len(verts) - 1
for j in range(segments):
    tris.append((last + j, bottom, last + (j + 1) % segments))
target = [tuple(swell * c for c in v) for v in verts]
times = [0.25 * k for k in range(241)]
weights = [(1 - math.cos(2 * math.pi * t / 4.0)) / 2 for t in times]

# The add-on's own writer (pure Python), loaded from its file without Blender.
spec = importlib.util.spec_from_file_location(
    "relexport_author", Path(__file__).resolve().parent.parent / "exporters/blender/relexport_blender/author.py")
author = importlib.util.module_from_spec(spec)
spec.loader.exec_module(author)
rows = [(t, [w]) for t, w in zip(times, weights, strict=True)]
with open(out, "wb") as f:
    f.write(author.morph_glb("star", verts, tris, [target], ["swell"], rows))
