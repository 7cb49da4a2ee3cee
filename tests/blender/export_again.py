"""Export, change, export again, as a Blender user does it (headless bpy), for tests/blender.rs:

    python export_again.py BUILT.blend RELEXPORT OUT --report REPORT.json

Opens BUILT.blend (a scene `build` made), sets its frame range to 40..43 and authors it into
OUT/first; authors it again into OUT/again (the second click of Export); changes the first
object's velocity, saves that as OUT/changed.blend and authors it into OUT/first again (the
folder replaced). The report holds whether the second export wrote the first's bytes and,
after each export: the scene's frame range, the number of
authored collections and of [[object]] tables in the authored scene file, and which sequence
frame is visible at Blender frames 40 and 42.
"""
import argparse
import json
import os
import sys

import bpy

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "exporters", "blender"))
from relexport_blender.author import AUTHORED, author, register_properties  # noqa: E402
from relexport_blender.importer import visible_frame  # noqa: E402


def state(scene, result, out):
    with open(os.path.join(out, "scene", "scene.toml"), encoding="utf-8") as f:
        objects = sum(1 for line in f if line.strip() == "[[object]]")
    shown = {}
    for f in (40, 42):
        scene.frame_set(f)
        shown[f] = visible_frame(result)
    return {
        "range": [scene.frame_start, scene.frame_end],
        "collections": sum(1 for c in bpy.data.collections if c.get(AUTHORED)),
        "objects": objects,
        "shown": shown,
        "camera": scene.camera.name if scene.camera else None,
    }


def main():
    p = argparse.ArgumentParser()
    p.add_argument("blend")
    p.add_argument("relexport")
    p.add_argument("out")
    p.add_argument("--report", required=True)
    a = p.parse_args()
    bpy.ops.wm.open_mainfile(filepath=os.path.abspath(a.blend))
    register_properties()
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 40, 43
    report = {}
    first = os.path.join(a.out, "first")
    report["first"] = state(scene, author(scene, first, binary=a.relexport), first)
    again = os.path.join(a.out, "again")
    report["again"] = state(scene, author(scene, again, binary=a.relexport), again)
    frames = sorted(n for n in os.listdir(first) if n.startswith("frame_"))
    report["again_is_first"] = bool(frames) and all(
        open(os.path.join(first, n), "rb").read() == open(os.path.join(again, n), "rb").read()
        for n in frames)
    mesh = next(o for o in scene.objects if o.type == "MESH" and not any(
        c.get(AUTHORED) for c in o.users_collection))
    v = mesh.relativity.velocity
    mesh.relativity.velocity = (v[0] * 0.5, v[1] * 0.5, v[2] * 0.5)
    bpy.ops.wm.save_as_mainfile(filepath=os.path.join(a.out, "changed.blend"), copy=True)
    report["changed"] = state(scene, author(scene, first, binary=a.relexport), first)
    with open(a.report, "w", encoding="utf-8") as f:
        json.dump(report, f)


if __name__ == "__main__":
    main()
