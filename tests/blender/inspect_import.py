"""Imports a relexport sequence with relexport_blender (headless bpy) and writes what Blender
built as JSON, for tests/blender.rs to compare with the .glb files and the manifest.

    python inspect_import.py DIR --source bundle|frames --out REPORT.json

Per frame: its empty's custom properties, and per mesh object its name, vertex count, material
and the float _RGB_HDR / _RELATIVITY attributes as Blender holds them. Per Blender frame in the
scene's range: which frame empties are visible (scale > 0) and their meshes' vertex counts, at
the frame itself and 0.4 of a frame before and after it (frame k is meant to show from k − ½
to k + ½, which also keeps motion-blur subframes right).
"""
import argparse
import json
import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "exporters", "blender"))
from relexport_blender import import_sequence  # noqa: E402


def attribute(mesh, name):
    a = mesh.attributes[name]
    assert a.data_type == "FLOAT_VECTOR" and a.domain == "POINT", (name, a.data_type, a.domain)
    v = np.empty(3 * len(mesh.vertices), dtype=np.float32)
    a.data.foreach_get("vector", v)
    return [float(x) for x in v]


def main():
    p = argparse.ArgumentParser()
    p.add_argument("directory")
    p.add_argument("--source", default="auto")
    p.add_argument("--out", required=True)
    args = p.parse_args()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    r = import_sequence(args.directory, source=args.source)
    scene = bpy.context.scene
    frames = []
    for k, empty in r.frames:
        objects = []
        for child in sorted(empty.children, key=lambda o: o.name):
            objects.append({
                "name": child.get("object", child.name),
                "vertices": len(child.data.vertices),
                "material": child.material_slots[0].material.name,
                "rgb_hdr": attribute(child.data, "_RGB_HDR"),
                "relativity": attribute(child.data, "_RELATIVITY"),
                "gamma": child.get("gamma"),
            })
        frames.append({
            "index": k,
            "frame_prop": int(empty["frame"]),
            "observer_time": float(empty["observer_time"]),
            "objects": objects,
        })
    def shown():
        return [(k, sum(len(c.data.vertices) for c in e.children))
                for k, e in r.frames if e.matrix_world.to_scale()[0] > 0.5]

    visible = []
    for f in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(f)
        at = shown()
        scene.frame_set(f - 1, subframe=0.6)
        before = shown()
        scene.frame_set(f, subframe=0.4)
        after = shown()
        visible.append({"blender_frame": f, "shown": at, "before": before, "after": after})
    report = {
        "source": r.source,
        "fps": scene.render.fps / scene.render.fps_base,
        "frame_range": [scene.frame_start, scene.frame_end],
        "camera": scene.camera.name if scene.camera else None,
        "cameras": sum(1 for o in bpy.data.objects if o.type == "CAMERA"),
        "resolution": [scene.render.resolution_x, scene.render.resolution_y],
        "view_transform": scene.view_settings.view_transform,
        "relexport": scene["relexport"].to_dict(),
        "frames": frames,
        "visible": visible,
    }
    with open(args.out, "w") as f:
        json.dump(report, f)


if __name__ == "__main__":
    main()
