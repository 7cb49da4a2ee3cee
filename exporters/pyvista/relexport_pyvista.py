#!/usr/bin/env python3
"""Render relexport frames with pyvista (VTK), off-screen.

  python relexport_pyvista.py render FRAME.glb -o out.png [--size 640x360] [--hdr [--exposure E]]
  python relexport_pyvista.py sequence DIR -o out.gif|out.mp4 [--size 320x180] [--hdr]
  python relexport_pyvista.py turntable FRAME.glb -o out.gif|out.mp4 [--steps 36] [--elevation 20]

The camera is the frame's own `observer` camera (position at the origin, orientation and
vertical field of view from the .glb). Colours are emitted, so lighting is off. VTK takes 8-bit
colours as sRGB-encoded, so the linear COLOR_0 (or, with --hdr, exposure × _RGB_HDR, clamped
keeping hue) is sRGB-encoded first. A textured object (one with TEXCOORD_0 and no COLOR_0) shows
the observed texture relexport baked into the frame, an 8-bit sRGB PNG, as it is. A sequence is
rendered frame by frame from sequence.json into an animated GIF or an H.264 mp4 at the scene's
fps. A turntable orbits a camera around one frame's apparent geometry (the shape the observer's
eye reconstructs, seen from outside) in --steps views.

It reads the output format `relexport-sequence` version 1 (exporters/OUTPUT_FORMAT.md): a
sequence.json of another format or version is refused, also the one beside a single frame.
"""
import argparse
import json
import math
import os
import struct
import sys

import numpy as np
import pyvista as pv

FORMAT = "relexport-sequence"
VERSION = 1


def read_manifest(path):
    """The parsed sequence.json at ``path``; SystemExit naming the file if it is not this format."""
    try:
        with open(path, encoding="utf-8") as f:
            m = json.load(f)
    except FileNotFoundError:
        raise SystemExit(f"{path}: no such file (export a sequence first)") from None
    except json.JSONDecodeError as e:
        raise SystemExit(f"{path}: not JSON: {e}") from None
    if not isinstance(m, dict) or m.get("format") != FORMAT:
        got = m.get("format") if isinstance(m, dict) else None
        raise SystemExit(f"{path}: format is {got!r}, expected {FORMAT!r}")
    if m.get("version") != VERSION:
        raise SystemExit(f"{path}: version {m.get('version')!r} is not supported (expected {VERSION})")
    return m


def check_beside(frame):
    """Refuses a frame whose folder's sequence.json, if there is one, is not this format."""
    manifest = os.path.join(os.path.dirname(os.path.abspath(frame)), "sequence.json")
    if os.path.isfile(manifest):
        read_manifest(manifest)


def glb_json(path):
    """The JSON chunk of a .glb file."""
    with open(path, "rb") as f:
        head = f.read(20)
        if head[:4] != b"glTF":
            raise SystemExit(f"{path}: not a binary glTF file")
        length = struct.unpack("<I", head[12:16])[0]
        return json.loads(f.read(length))


def glb_images(path):
    """The images embedded in a .glb, in the order of its textured meshes' materials (decoded as
    (H, W, 3) uint8 arrays)."""
    import io

    from PIL import Image

    doc = glb_json(path)
    with open(path, "rb") as f:
        data = f.read()
    json_len = struct.unpack("<I", data[12:16])[0]
    bin_start = 20 + json_len + 8
    out = []
    for mesh in doc.get("meshes", []):
        for prim in mesh["primitives"]:
            material = doc["materials"][prim.get("material", 0)]
            info = material.get("pbrMetallicRoughness", {}).get("baseColorTexture")
            if info is None:
                continue
            image = doc["images"][doc["textures"][info["index"]]["source"]]
            view = doc["bufferViews"][image["bufferView"]]
            start = bin_start + view.get("byteOffset", 0)
            png = data[start:start + view["byteLength"]]
            out.append(np.asarray(Image.open(io.BytesIO(png)).convert("RGB")))
    return out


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


def scene_plotter(path, size, hdr=False, exposure=1.0):
    """An off-screen plotter holding the frame's meshes with their sRGB-encoded colours."""
    plotter = pv.Plotter(off_screen=True, window_size=size)
    plotter.set_background("black")
    images = iter(glb_images(path))
    for mesh in meshes(pv.read(path)):
        if "COLOR_0" not in mesh.point_data and "TEXCOORD_0" in mesh.point_data:
            # glTF's v runs down the image, VTK's texture coordinate t up from its first row.
            uv = np.asarray(mesh.point_data["TEXCOORD_0"], dtype=np.float64)
            mesh.active_texture_coordinates = np.column_stack([uv[:, 0], 1.0 - uv[:, 1]])
            texture = pv.Texture(next(images))
            texture.interpolate = True
            plotter.add_mesh(mesh, texture=texture, lighting=False, show_scalar_bar=False)
            continue
        if hdr:
            colours = display(np.asarray(mesh.point_data["_RGB_HDR"], dtype=np.float64) * exposure)
        else:
            colours = np.asarray(mesh.point_data["COLOR_0"], dtype=np.float64)[:, :3]
        mesh.point_data["display_srgb"] = srgb8(colours)
        plotter.add_mesh(mesh, scalars="display_srgb", rgb=True, lighting=False, show_scalar_bar=False)
    return plotter


def render(path, size, hdr=False, exposure=1.0):
    """The frame as an (H, W, 3) uint8 image, seen by its observer camera."""
    look, up, fov = observer_camera(glb_json(path))
    plotter = scene_plotter(path, size, hdr, exposure)
    plotter.camera.position = (0.0, 0.0, 0.0)
    plotter.camera.focal_point = tuple(look)
    plotter.camera.up = tuple(up)
    plotter.camera.view_angle = fov
    plotter.camera.clipping_range = (0.01, 1e7)
    image = plotter.screenshot(return_img=True)
    plotter.close()
    return image


def turntable(path, size, steps, elevation_deg=20.0, hdr=False, exposure=1.0):
    """``steps`` views of the frame's geometry from a camera orbiting its bounding-box centre
    about the frame's up axis, far enough that the bounding sphere fills 1/1.2 of the view,
    ``elevation_deg`` above the horizon."""
    _, up, fov = observer_camera(glb_json(path))
    up = up / np.linalg.norm(up)
    plotter = scene_plotter(path, size, hdr, exposure)
    lo, hi = np.array(plotter.bounds[0::2]), np.array(plotter.bounds[1::2])
    centre, radius = (lo + hi) / 2.0, max(np.linalg.norm(hi - lo) / 2.0, 1e-9)
    # A horizontal basis (a, b) perpendicular to up.
    a = np.cross(up, [1.0, 0.0, 0.0])
    if np.linalg.norm(a) < 1e-6:
        a = np.cross(up, [0.0, 0.0, 1.0])
    a /= np.linalg.norm(a)
    b = np.cross(up, a)
    distance = 1.2 * radius / math.sin(math.radians(min(fov, 120.0)) / 2.0)
    el = math.radians(elevation_deg)
    images = []
    for i in range(steps):
        phi = 2.0 * math.pi * i / steps
        d = math.cos(el) * (math.cos(phi) * a + math.sin(phi) * b) + math.sin(el) * up
        plotter.camera.position = tuple(centre + distance * d)
        plotter.camera.focal_point = tuple(centre)
        plotter.camera.up = tuple(up)
        plotter.camera.view_angle = fov
        plotter.camera.clipping_range = (max(distance - 2.0 * radius, distance * 1e-4), distance + 2.0 * radius)
        plotter.render()
        images.append(plotter.screenshot(return_img=True))
    plotter.close()
    return images


def write_animation(images, path, fps):
    """An animated GIF or (by extension .mp4) an H.264 video of equal-sized RGB images."""
    if path.lower().endswith(".mp4"):
        try:
            import imageio.v2 as imageio
        except ImportError:
            raise SystemExit("mp4 output needs imageio and imageio-ffmpeg (scripts/setup.sh installs them)") from None
        # H.264 wants even sizes; yuv420p keeps the file playable everywhere.
        h, w = images[0].shape[:2]
        with imageio.get_writer(path, fps=fps, codec="libx264", macro_block_size=2,
                                pixelformat="yuv420p", ffmpeg_params=["-crf", "18"]) as writer:
            for im in images:
                writer.append_data(im[: h - h % 2, : w - w % 2])
    elif path.lower().endswith(".gif"):
        from PIL import Image

        frames = [Image.fromarray(im) for im in images]
        frames[0].save(path, save_all=True, append_images=frames[1:], loop=0,
                       duration=max(10, round(1000.0 / fps)))
    else:
        raise SystemExit(f"{path}: expected a .gif or .mp4 output")


def parse_size(text):
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise SystemExit(f"--size {text}: expected WxH, e.g. 640x360") from None
    if not (0 < w <= 16384 and 0 < h <= 16384):
        raise SystemExit(f"--size {text}: sizes must be in 1..16384")
    return w, h


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("render", help="render one frame to a PNG")
    r.add_argument("frame")
    s = sub.add_parser("sequence", help="render a sequence folder to an animated GIF or mp4")
    s.add_argument("folder")
    t = sub.add_parser("turntable", help="orbit a camera around one frame's geometry (GIF or mp4)")
    t.add_argument("frame")
    t.add_argument("--steps", type=int, default=36, help="views in one turn (default 36)")
    t.add_argument("--elevation", type=float, default=20.0, help="camera elevation, degrees (default 20)")
    t.add_argument("--fps", type=float, default=12.0, help="playback rate (default 12)")
    for p in (r, s, t):
        p.add_argument("-o", "--output", required=True)
        p.add_argument("--size", default="640x360")
        p.add_argument("--hdr", action="store_true", help="colour from _RGB_HDR instead of COLOR_0")
        p.add_argument("--exposure", type=float, default=1.0)
    a = ap.parse_args(argv)
    size = parse_size(a.size)
    from PIL import Image

    if a.command in ("render", "turntable") and not os.path.isfile(a.frame):
        raise SystemExit(f"{a.frame}: no such file")
    if a.command in ("render", "turntable"):
        check_beside(a.frame)
    if a.command == "render":
        Image.fromarray(render(a.frame, size, a.hdr, a.exposure)).save(a.output)
    elif a.command == "turntable":
        if a.steps < 2:
            raise SystemExit(f"--steps {a.steps}: at least 2")
        if not a.fps > 0:
            raise SystemExit(f"--fps {a.fps}: must be positive")
        write_animation(turntable(a.frame, size, a.steps, a.elevation, a.hdr, a.exposure), a.output, a.fps)
    else:
        manifest = os.path.join(a.folder, "sequence.json")
        m = read_manifest(manifest)
        frames = [render(os.path.join(a.folder, e["file"]), size, a.hdr, a.exposure)
                  for e in m["frames"] if e["file"].endswith(".glb")]
        if not frames:
            raise SystemExit(f"{manifest}: no .glb frames listed")
        write_animation(frames, a.output, m.get("fps", 24))
    return 0


if __name__ == "__main__":
    sys.exit(main())
