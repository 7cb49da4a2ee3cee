"""Writes the pulsing star of examples/pulsing_star.toml as a .glb (the path given, normally
examples/meshes/pulsing_star.glb): a UV sphere of radius 1 (24 rings, 48 segments) with one morph
target that moves every vertex 0.3 outwards, and a LINEAR weights animation keyed every 0.25 s
over 0..60 s: w(τ) = (1 − cos(2πτ/4))/2, one beat per 4 units of the star's own time."""
import json
import math
import struct
import sys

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

chunks, views, accessors = [], [], []


def add(data, count, kind, component=5126, bounds=None):
    offset = sum(len(c) for c in chunks)
    chunks.append(data + b"\0" * (-len(data) % 4))
    views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(data)})
    acc = {"bufferView": len(views) - 1, "componentType": component, "count": count, "type": kind}
    if bounds is not None:
        acc["min"], acc["max"] = bounds
    accessors.append(acc)
    return len(accessors) - 1


def vec3(values):
    return b"".join(struct.pack("<3f", *v) for v in values)


position = add(vec3(verts), len(verts), "VEC3", bounds=([-1.0] * 3, [1.0] * 3))
swollen = add(vec3(target), len(target), "VEC3")
indices = add(b"".join(struct.pack("<3H", *t) for t in tris), 3 * len(tris), "SCALAR", 5123)
time_acc = add(struct.pack(f"<{len(times)}f", *times), len(times), "SCALAR",
               bounds=([times[0]], [times[-1]]))
weight_acc = add(struct.pack(f"<{len(weights)}f", *weights), len(weights), "SCALAR")
blob = b"".join(chunks)
doc = {
    "asset": {"version": "2.0", "generator": "scripts/pulsing_star.py"},
    "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"name": "star", "mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": position}, "indices": indices,
                                "targets": [{"POSITION": swollen}]}],
                "weights": [0.0], "extras": {"targetNames": ["swell"]}}],
    "animations": [{"name": "beat",
                    "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}],
                    "samplers": [{"input": time_acc, "output": weight_acc,
                                  "interpolation": "LINEAR"}]}],
    "accessors": accessors, "bufferViews": views, "buffers": [{"byteLength": len(blob)}],
}
text = json.dumps(doc, separators=(",", ":")).encode()
text += b" " * (-len(text) % 4)
with open(out, "wb") as f:
    f.write(struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + 8 + len(blob)))
    f.write(struct.pack("<II", len(text), 0x4E4F534A) + text)
    f.write(struct.pack("<II", len(blob), 0x004E4942) + blob)
