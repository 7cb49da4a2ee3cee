"""Headless use with the PyPI ``bpy`` module.

    python -m relexport_blender import DIR [--save OUT.blend] [--source auto|bundle|frames]
    python -m relexport_blender render DIR -o OUT.png|OUTDIR [--frame K | --frames A..B]
                                      [--size WxH] [--samples N] [--engine cycles|workbench]
                                      [--keep-hue] [--blink PERIOD]
    python -m relexport_blender author SCENE.blend -o DIR [--relexport PATH] [--save OUT.blend]
                                      [--render OUT] [-- extra relexport export options]
    python -m relexport_blender build SCENE.toml -o OUT.blend [--relexport PATH]
    python -m relexport_blender panel-table      (the README's table of the panel's fields)

(with ``exporters/blender`` on PYTHONPATH). Errors name the file or value and exit with 1.
"""

import argparse
import json
import os
import sys


def _range(text):
    a, sep, b = text.partition("..")
    try:
        first = int(a)
        last = int(b.lstrip("=")) if sep else first
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected A..B (inclusive) or a single frame K") from None
    if first < 0 or last < first:
        raise argparse.ArgumentTypeError(f"{text!r}: expected 0 <= A <= B")
    return first, last


def _size(text):
    w, sep, h = text.partition("x")
    try:
        size = int(w), int(h)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected WxH, e.g. 320x180") from None
    if not sep or min(size) < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: expected WxH with W, H >= 1")
    return size


def main(argv=None):
    p = argparse.ArgumentParser(
        prog="python -m relexport_blender",
        description="Import relexport sequences into Blender and render them (headless bpy).",
    )
    sub = p.add_subparsers(dest="command", required=True)
    imp = sub.add_parser("import", help="import DIR into a new scene; print what was built")
    imp.add_argument("directory", metavar="DIR", help="folder written by `relexport export`")
    imp.add_argument("--save", metavar="OUT.blend", help="save the result as a .blend file")
    imp.add_argument("--source", choices=["auto", "bundle", "frames"], default="auto",
                     help="frames from the bundle (sequence.glb) or the per-frame files (default: auto)")
    imp.add_argument("--json", action="store_true", help="print the summary as JSON")
    ren = sub.add_parser("render", help="render frames of DIR to PNG")
    ren.add_argument("directory", metavar="DIR", help="folder written by `relexport export`")
    ren.add_argument("-o", "--output", required=True,
                     help="a .png file (one frame) or a folder for render_NNNNN.png")
    which = ren.add_mutually_exclusive_group()
    which.add_argument("--frame", type=_range, metavar="K", help="one frame")
    which.add_argument("--frames", type=_range, metavar="A..B", help="inclusive range (default: all)")
    ren.add_argument("--size", type=_size, metavar="WxH", help="image size (default: the scene's)")
    ren.add_argument("--samples", type=int, default=16, help="Cycles samples per pixel (default 16)")
    ren.add_argument("--engine", choices=["cycles", "workbench"], default="cycles",
                     help="cycles: emission from _RGB_HDR (default); workbench: 8-bit COLOR_0, fast")
    ren.add_argument("--source", choices=["auto", "bundle", "frames"], default="auto")
    for q in (imp, ren):
        q.add_argument("--keep-hue", action="store_true",
                       help="scale colours brighter than 1 down as a whole (as relexport's preview) "
                            "instead of letting the view transform clip each channel")
        q.add_argument("--blink", type=float, metavar="PERIOD",
                       help="switch each point's emission on and off with its own clock reading "
                            "(_RELATIVITY.y): on for the first half of every PERIOD of proper time")
    aut = sub.add_parser("author", help="Blender scene -> relexport scene and meshes -> "
                         "relexport export -> the frames imported into a new collection")
    aut.add_argument("blend", metavar="SCENE.blend", help="the Blender file to author from")
    aut.add_argument("-o", "--output", required=True, metavar="DIR",
                     help="folder for the frames (its scene/ subfolder gets the scene file and meshes)")
    aut.add_argument("--relexport", metavar="PATH", help="the relexport binary (default: on PATH)")
    aut.add_argument("--save", metavar="OUT.blend",
                     help="save the Blender file with the imported frames (the input is never changed)")
    aut.add_argument("--render", metavar="OUT", help="render the frames too (a folder, or a .png for one frame)")
    aut.add_argument("--no-import", action="store_true", help="only write the scene and export the frames")
    aut.add_argument("export_args", nargs="*", metavar="-- OPTION",
                     help="extra options for relexport export (after --)")
    bld = sub.add_parser("build", help="relexport scene file -> a Blender scene to author from "
                         "(objects, camera, suns and the Relativity settings)")
    bld.add_argument("scene", metavar="SCENE.toml", help="the relexport scene file")
    bld.add_argument("-o", "--output", required=True, metavar="OUT.blend", help="the Blender file to write")
    bld.add_argument("--relexport", metavar="PATH", help="the relexport binary (default: on PATH)")
    sub.add_parser("panel-table", help="print the Markdown table of the Relativity panels' fields "
                   "(from the scene schema; the README's table)")
    # Everything after "--" goes to relexport export as it is (argparse would take it apart).
    argv = list(sys.argv[1:] if argv is None else argv)
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    argv = argv[:argv.index("--")] if "--" in argv else argv
    args = p.parse_args(argv)
    if args.command == "author":
        args.export_args = [*args.export_args, *extra]
    elif extra:
        p.error(f"options after -- are for author only: {' '.join(extra)}")

    if args.command == "panel-table":
        from .author import panel_table

        print(panel_table(), end="")
        return 0
    try:
        import bpy
    except ImportError:
        print("relexport_blender: needs Blender's Python module `bpy` (pip install bpy, CPython 3.11)",
              file=sys.stderr)
        return 1
    from .importer import import_sequence, render_frames

    if args.command == "author":
        return _author(args)
    if args.command == "build":
        return _build(args)

    try:
        if args.command == "import":
            bpy.ops.wm.read_factory_settings(use_empty=True)
            r = import_sequence(args.directory, source=args.source, keep_hue=args.keep_hue,
                                blink_period=args.blink)
            scene = bpy.context.scene
            summary = {
                "scene": r.scene_name,
                "source": r.source,
                "frames": [k for k, _ in r.frames],
                "fps": scene.render.fps / scene.render.fps_base,
                "frame_range": [scene.frame_start, scene.frame_end],
                "camera": r.camera.name,
            }
            if args.save:
                bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.save))
                summary["saved"] = args.save
            if args.json:
                print(json.dumps(summary))
            else:
                print(f"imported {len(r.frames)} frame(s) of \"{r.scene_name}\" from the {r.source} "
                      f"at {summary['fps']:g} fps, frames {scene.frame_start}..{scene.frame_end}"
                      + (f"; saved {args.save}" if args.save else ""))
        else:
            if args.samples < 1:
                raise ValueError(f"--samples {args.samples}: must be at least 1")
            frames = args.frame or args.frames
            engine = "CYCLES" if args.engine == "cycles" else "BLENDER_WORKBENCH"
            paths = render_frames(args.directory, args.output, frames=frames, size=args.size,
                                  samples=args.samples, engine=engine, source=args.source,
                                  keep_hue=args.keep_hue, blink_period=args.blink)
            print(f"rendered {len(paths)} frame(s) to {args.output}")
    except ValueError as e:
        print(f"relexport_blender: {e}", file=sys.stderr)
        return 1
    return 0


def _author(args):
    import bpy

    from .author import AuthorError, author, register_properties, unused_animation

    if not os.path.isfile(args.blend):
        print(f"relexport_blender: {args.blend}: no such file", file=sys.stderr)
        return 1
    try:
        bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.blend))
        register_properties()
        scene = bpy.context.scene
        for note in unused_animation(scene):
            print(f"relexport_blender: warning: {note}", file=sys.stderr)
        shown = [-1]

        def progress(done, total):
            if done != shown[0]:
                shown[0] = done
                print(f"\rrelexport: {done}/{total} frames", end="", file=sys.stderr, flush=True)

        result = author(scene, os.path.abspath(args.output), binary=args.relexport,
                        progress=progress, import_frames=not args.no_import,
                        extra_args=args.export_args)
        print(file=sys.stderr)
        if result is not None and args.save:
            bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.save), copy=True)
        if args.render:
            from .importer import render_frames

            render_frames(os.path.abspath(args.output), args.render)
        frames = len(result.frames) if result is not None else 0
        print(f"authored {args.output} from {args.blend}"
              + (f": {frames} frame(s) imported" if result is not None else ""))
    except (AuthorError, ValueError, OSError, RuntimeError) as e:
        print(f"relexport_blender: {e}", file=sys.stderr)
        return 1
    return 0


def _build(args):
    import tomllib

    import bpy

    from .author import AuthorError
    from .build import build

    if not os.path.isfile(args.scene):
        print(f"relexport_blender: {args.scene}: no such file", file=sys.stderr)
        return 1
    try:
        bpy.ops.wm.read_factory_settings(use_empty=True)
        out = os.path.abspath(args.output)
        mesh_dir = os.path.splitext(out)[0] + ".meshes"
        scene = build(os.path.abspath(args.scene), binary=args.relexport, mesh_dir=mesh_dir)
        bpy.ops.wm.save_as_mainfile(filepath=out)
        print(f"built {args.output} from {args.scene}: {len(scene.objects)} Blender object(s)")
    except (AuthorError, ValueError, OSError, RuntimeError, KeyError, tomllib.TOMLDecodeError) as e:
        print(f"relexport_blender: {args.scene}: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
