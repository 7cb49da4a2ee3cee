#!/usr/bin/env python3
"""Render relexport frames with pyvista (VTK), off-screen.

  python relexport_pyvista.py render FRAME.glb -o out.png [--size 640x360] [--hdr [--exposure E]]
  python relexport_pyvista.py sequence DIR -o out.gif [--size 320x180] [--hdr]

The camera is the frame's own `observer` camera (position at the origin, orientation and vertical
field of view from the .glb). Colours are emitted, so lighting is off. VTK takes 8-bit colours as
sRGB-encoded, so the linear COLOR_0 (or, with --hdr, exposure × _RGB_HDR, clamped keeping hue) is
sRGB-encoded first. A sequence is rendered frame by frame from sequence.json into an animated GIF
at the scene's fps.
"""
import argparse
import json
import math
import os
import struct
import sys

import numpy as np
import pyvista as pv


def glb_json(path):
    """The JSON chunk of a .glb file."""
    with open(path, "rb") as f:
        head = f.read(20)
        if head[:4] != b"glTF":
            raise SystemExit(f"{path}: not a binary glTF file")
        length = struct.unpack("<I", head[12:16])[0]
        return json.loads(f.read(length))


def quat_rotate(q, v):
    x, y, z, w = q
    qv = np.array([x, y, z])
    t = 2.0 * np.cross(qv, v)
    return v + w * t + np.cross(qv, t)


def observer_camera(doc):
    for node in doc.get("nodes", []):
        if node.get("name") == "observer" and "camera" in node:
            q = node.get("rotation", [0.0, 0.0, 0.0, 1.0])
            cam = doc["cameras"][node["camera"]]["perspective"]
            look = quat_rotate(q, np.array([0.0, 0.0, -1.0]))
            up = quat_rotate(q, np.array([0.0, 1.0, 0.0]))
            return look, up, math.degrees(cam["yfov"])
    raise SystemExit("no observer camera in the frame")


def srgb8(linear):
    c = np.clip(linear, 0.0, 1.0)
    s = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)
    return np.round(s * 255.0).astype(np.uint8)


def display(rgb):
    """Hue-preserving clamp: negatives to 0, then scale down so no channel exceeds 1."""
    c = np.maximum(rgb, 0.0)
    m = np.maximum(c.max(axis=1, keepdims=True), 1.0)
    return c / m


def meshes(block):
    if isinstance(block, pv.MultiBlock):
        for i in range(block.n_blocks):
            if block[i] is not None:
                yield from meshes(block[i])
    elif block is not None and block.n_points > 0:
        yield block


def render(path, size, hdr=False, exposure=1.0):
    """The frame as an (H, W, 3) uint8 image."""
    doc = glb_json(path)
    look, up, fov = observer_camera(doc)
    plotter = pv.Plotter(off_screen=True, window_size=size)
    plotter.set_background("black")
    for mesh in meshes(pv.read(path)):
        if hdr:
            colours = display(np.asarray(mesh.point_data["_RGB_HDR"], dtype=np.float64) * exposure)
        else:
            colours = np.asarray(mesh.point_data["COLOR_0"], dtype=np.float64)[:, :3]
        mesh.point_data["display_srgb"] = srgb8(colours)
        plotter.add_mesh(mesh, scalars="display_srgb", rgb=True, lighting=False, show_scalar_bar=False)
    plotter.camera.position = (0.0, 0.0, 0.0)
    plotter.camera.focal_point = tuple(look)
    plotter.camera.up = tuple(up)
    plotter.camera.view_angle = fov
    plotter.camera.clipping_range = (0.01, 1e7)
    image = plotter.screenshot(return_img=True)
    plotter.close()
    return image


def parse_size(text):
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise SystemExit(f"--size {text}: expected WxH, e.g. 640x360")
    if not (0 < w <= 16384 and 0 < h <= 16384):
        raise SystemExit(f"--size {text}: sizes must be in 1..16384")
    return w, h


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("render", help="render one frame to a PNG")
    r.add_argument("frame")
    s = sub.add_parser("sequence", help="render a sequence folder to an animated GIF")
    s.add_argument("folder")
    for p in (r, s):
        p.add_argument("-o", "--output", required=True)
        p.add_argument("--size", default="640x360")
        p.add_argument("--hdr", action="store_true", help="colour from _RGB_HDR instead of COLOR_0")
        p.add_argument("--exposure", type=float, default=1.0)
    a = ap.parse_args(argv)
    size = parse_size(a.size)
    from PIL import Image

    if a.command == "render":
        if not os.path.isfile(a.frame):
            raise SystemExit(f"{a.frame}: no such file")
        Image.fromarray(render(a.frame, size, a.hdr, a.exposure)).save(a.output)
    else:
        manifest = os.path.join(a.folder, "sequence.json")
        if not os.path.isfile(manifest):
            raise SystemExit(f"{manifest}: no such file (export a sequence first)")
        with open(manifest) as f:
            m = json.load(f)
        frames = [Image.fromarray(render(os.path.join(a.folder, e["file"]), size, a.hdr, a.exposure))
                  for e in m["frames"] if e["file"].endswith(".glb")]
        if not frames:
            raise SystemExit(f"{manifest}: no .glb frames listed")
        frames[0].save(a.output, save_all=True, append_images=frames[1:], loop=0,
                       duration=max(10, round(1000.0 / m.get("fps", 24))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
