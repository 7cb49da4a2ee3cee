"""Import a relexport sequence into the current Blender scene, and render it.

Frame k of the sequence is shown on Blender frame k: its objects hang under an empty
``frame_NNNNN`` whose scale is 1 from frame k − ½ to k + ½ and 0 otherwise (CONSTANT keys). The
bundle (``sequence.glb``) carries exactly this as a glTF STEP animation, which Blender's glTF
importer turns into constant keys at time × fps; the keys sit half a frame early so that float
rounding in that product never shows the neighbouring mesh. The per-frame files get the same
keys from this module.
"""

import json
import os
import sys
from contextlib import contextmanager
from dataclasses import dataclass, field

FORMAT = "relexport-sequence"
VERSION = 1
MATERIAL_NAME = "relexport emission (_RGB_HDR)"
MATERIAL_NAME_KEEP_HUE = "relexport emission (_RGB_HDR, hue kept)"
WORLD_NAME = "relexport black"


@dataclass
class ImportResult:
    """What :func:`import_sequence` built."""

    scene_name: str
    source: str
    fps: float
    collection: object
    camera: object
    frames: list = field(default_factory=list)  # [(frame index, frame empty)]


def read_manifest(directory):
    """The parsed ``sequence.json`` of ``directory``; ValueError naming the file if unusable."""
    path = os.path.join(directory, "sequence.json")
    try:
        with open(path, encoding="utf-8") as f:
            m = json.load(f)
    except FileNotFoundError:
        raise ValueError(f"{path}: no sequence.json (export a scene with `relexport export` first)") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not JSON: {e}") from None
    if m.get("format") != FORMAT:
        raise ValueError(f"{path}: format is {m.get('format')!r}, expected {FORMAT!r}")
    if m.get("version") != VERSION:
        raise ValueError(f"{path}: version {m.get('version')!r} is not supported (expected {VERSION})")
    if not m.get("frames"):
        raise ValueError(f"{path}: lists no frames")
    fps = m.get("fps")
    if not isinstance(fps, (int, float)) or not fps > 0:
        raise ValueError(f"{path}: fps {fps!r} must be a positive number")
    return m


def blender_fps(fps):
    """(render.fps, render.fps_base) that play at ``fps``: Blender plays fps / fps_base."""
    whole = max(1, round(fps))
    return whole, whole / fps


@contextmanager
def _importer_fps(scene, fps):
    """Sets the scene so that Blender's glTF importer maps time t to frame t·fps.

    The importer multiplies by render.fps × render.fps_base (not fps / fps_base); for whole fps
    the two agree, for 29.97 they do not. Afterwards the playback rate is set right.
    """
    whole, base = blender_fps(fps)
    scene.render.fps = whole
    scene.render.fps_base = fps / whole
    try:
        yield
    finally:
        scene.render.fps = whole
        scene.render.fps_base = base


def _import_gltf(path):
    """Imports one .glb; returns the objects it created."""
    import bpy

    if not os.path.isfile(path):
        raise ValueError(f"{path}: listed in sequence.json but missing")
    before = set(bpy.data.objects)
    result = bpy.ops.import_scene.gltf(
        filepath=path, merge_vertices=False, import_scene_extras=True, loglevel=50
    )
    if "FINISHED" not in result:
        raise ValueError(f"{path}: Blender's glTF importer failed ({result})")
    return [o for o in bpy.data.objects if o not in before]


def _relink(objects, collection):
    for o in objects:
        for c in list(o.users_collection):
            c.objects.unlink(o)
        collection.objects.link(o)


def emission_material(keep_hue=False, blink_period=None):
    """The shared material: emission = the float ``_RGB_HDR`` attribute, strength 1.

    With ``blink_period`` (scene time units) the emission is switched on and off by each
    vertex's own clock reading at emission (``_RELATIVITY``.y): on while that reading is in the
    first half of a period. Every point then blinks at the rate the observer sees its clock run
    — time dilation and the Doppler effect on a clock, made visible in a final render.

    With ``keep_hue`` the colour is first divided by max(1, its largest channel), the same
    hue-keeping clamp as relexport's own preview and ``COLOR_0``; without it the full HDR value
    is emitted and the view transform clips each channel on its own (bright blue-shifted light
    turns white).
    """
    import bpy

    name = MATERIAL_NAME_KEEP_HUE if keep_hue else MATERIAL_NAME
    if blink_period is not None:
        name += f", blinking every {blink_period:g}"
    mat = bpy.data.materials.get(name)
    if mat is not None:
        return mat
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    attr = nodes.new("ShaderNodeAttribute")
    attr.attribute_type = "GEOMETRY"
    attr.attribute_name = "_RGB_HDR"
    emit = nodes.new("ShaderNodeEmission")
    emit.inputs["Strength"].default_value = 1.0
    out = nodes.new("ShaderNodeOutputMaterial")
    colour = attr.outputs["Vector"]
    def node(kind, operation=None, *inputs):
        """A math node fed by `inputs` (sockets or constants), placed in a row below."""
        n = nodes.new(kind)
        if operation:
            n.operation = operation
        for k, v in enumerate(inputs):
            if isinstance(v, (int, float)):
                n.inputs[k].default_value = float(v)
            else:
                links.new(v, n.inputs[k])
        n.location = (-900 + 140 * len(chain), -250)
        chain.append(n)
        return n

    chain = []
    if keep_hue:
        # colour / max(1, r, g, b)
        sep = node("ShaderNodeSeparateXYZ", None, colour)
        m = node("ShaderNodeMath", "MAXIMUM", sep.outputs["X"], sep.outputs["Y"])
        m = node("ShaderNodeMath", "MAXIMUM", m.outputs["Value"], sep.outputs["Z"])
        m = node("ShaderNodeMath", "MAXIMUM", m.outputs["Value"], 1.0)
        colour = node("ShaderNodeVectorMath", "DIVIDE", colour, m.outputs["Value"]).outputs["Vector"]
    if blink_period is not None:
        # colour × (fract(clock / period) < ½), clock = _RELATIVITY.y; fract(x) = x − floor(x)
        rel = nodes.new("ShaderNodeAttribute")
        rel.attribute_type = "GEOMETRY"
        rel.attribute_name = "_RELATIVITY"
        rel.location = (-900, -450)
        sep = node("ShaderNodeSeparateXYZ", None, rel.outputs["Vector"])
        phase = node("ShaderNodeMath", "DIVIDE", sep.outputs["Y"], float(blink_period))
        frac = node("ShaderNodeMath", "FRACT", phase.outputs["Value"])
        on = node("ShaderNodeMath", "LESS_THAN", frac.outputs["Value"], 0.5)
        gate = node("ShaderNodeVectorMath", "SCALE", colour)
        links.new(on.outputs["Value"], gate.inputs["Scale"])
        colour = gate.outputs["Vector"]
    links.new(colour, emit.inputs["Color"])
    links.new(emit.outputs["Emission"], out.inputs["Surface"])
    attr.location, emit.location, out.location = (-800, 0), (100, 0), (350, 0)
    return mat


def texture_material(image):
    """A textured object's material: emission = its baked texture (the observed colour of every
    texel, as relexport wrote it in 8-bit sRGB) through its TEXCOORD_0, sampled linearly and
    clamped at the edges, strength 1. Textures bake the colour per texel, so per-vertex
    ``_RGB_HDR`` is not used."""
    import bpy

    name = f"relexport emission (texture {image.name})"
    mat = bpy.data.materials.get(name)
    if mat is not None:
        return mat
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    uv = nodes.new("ShaderNodeUVMap")
    tex = nodes.new("ShaderNodeTexImage")
    tex.image = image
    tex.interpolation = "Linear"
    tex.extension = "EXTEND"
    image.colorspace_settings.name = "sRGB"
    emit = nodes.new("ShaderNodeEmission")
    emit.inputs["Strength"].default_value = 1.0
    out = nodes.new("ShaderNodeOutputMaterial")
    links.new(uv.outputs["UV"], tex.inputs["Vector"])
    links.new(tex.outputs["Color"], emit.inputs["Color"])
    links.new(emit.outputs["Emission"], out.inputs["Surface"])
    uv.location, tex.location, emit.location, out.location = (-700, 0), (-450, 0), (100, 0), (350, 0)
    return mat


def _black_world():
    import bpy

    world = bpy.data.worlds.get(WORLD_NAME) or bpy.data.worlds.new(WORLD_NAME)
    world.use_nodes = True
    bg = world.node_tree.nodes.get("Background")
    if bg is not None:
        bg.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        bg.inputs["Strength"].default_value = 0.0
    world.color = (0.0, 0.0, 0.0)
    return world


def _fcurves(obj):
    """The F-curves of an object's action (Blender 4.4+ keeps them per action slot)."""
    action = obj.animation_data.action
    slot = getattr(obj.animation_data, "action_slot", None)
    if slot is not None and getattr(action, "layers", None):
        for layer in action.layers:
            for strip in layer.strips:
                bag = strip.channelbag(slot)
                if bag is not None:
                    return list(bag.fcurves)
    return list(action.fcurves)


def _key_visibility(empty, k, first, last):
    """Scale 1 on frames (k − ½, k + ½], 0 elsewhere, as CONSTANT keys (what the bundle holds)."""
    if k > first:
        empty.scale = (0.0, 0.0, 0.0)
        empty.keyframe_insert("scale", frame=first - 0.5)
    empty.scale = (1.0, 1.0, 1.0)
    empty.keyframe_insert("scale", frame=k - 0.5)
    if k < last:
        empty.scale = (0.0, 0.0, 0.0)
        empty.keyframe_insert("scale", frame=k + 0.5)
    for fc in _fcurves(empty):
        for key in fc.keyframe_points:
            key.interpolation = "CONSTANT"


def _idprop(value):
    """A JSON value as something Blender's ID properties accept (None dropped)."""
    if isinstance(value, dict):
        return {k: _idprop(v) for k, v in value.items() if v is not None}
    if isinstance(value, list):
        return [_idprop(v) for v in value]
    return value


def _progress(what, i, n):
    if sys.stderr.isatty():
        print(f"\r{what} {i}/{n}", end="" if i < n else "\n", file=sys.stderr, flush=True)


def import_sequence(directory, source="auto", frames=None, keep_hue=False, blink_period=None,
                    frame_offset=0):
    """Imports the sequence in ``directory`` into the current scene.

    ``source``: "bundle" (``sequence.glb``, from ``export --bundle``), "frames" (the per-frame
    .glb files) or "auto" (the bundle when the manifest lists one). ``frames``: an inclusive
    (first, last) range of frame indices to import (per-frame files only), default all listed.
    ``keep_hue``, ``blink_period``: see :func:`emission_material`. ``frame_offset``: the Blender
    frame that shows sequence frame 0 (per-frame files; :func:`.author.import_authored` puts an
    authored sequence on the frames it was authored from). Returns an
    :class:`ImportResult`; raises ValueError naming the file for unusable input.
    """
    import bpy

    m = read_manifest(directory)
    if source not in ("auto", "bundle", "frames"):
        raise ValueError(f"source {source!r}: expected auto, bundle or frames")
    if source == "bundle" and not m.get("bundle"):
        raise ValueError(
            f"{os.path.join(directory, 'sequence.json')}: lists no bundle (export with --bundle)"
        )
    use_bundle = source == "bundle" or (source == "auto" and m.get("bundle") and frames is None)
    entries = m["frames"]
    if frames is not None:
        entries = [e for e in entries if frames[0] <= e["index"] <= frames[1]]
        if not entries:
            raise ValueError(f"frames {frames[0]}..{frames[1]}: none of them is in sequence.json")
    scene = bpy.context.scene
    collection = bpy.data.collections.new(f"relexport {m['scene']}")
    scene.collection.children.link(collection)
    if blink_period is not None and not blink_period > 0:
        raise ValueError(f"blink period {blink_period}: must be positive")
    material = emission_material(keep_hue, blink_period)
    created = []
    result = ImportResult(m["scene"], "bundle" if use_bundle else "frames", m["fps"], collection, None)

    with _importer_fps(scene, m["fps"]):
        if use_bundle:
            parts = m["bundle"]
            for i, part in enumerate(parts):
                _progress("importing bundle files", i, len(parts))
                objs = _import_gltf(os.path.join(directory, part["file"]))
                created += objs
            _progress("importing bundle files", len(parts), len(parts))
            for o in created:
                if o.type == "EMPTY" and o.parent is None and "frame" in o.keys():
                    result.frames.append((int(o["frame"]), o))
        else:
            first, last = entries[0]["index"], entries[-1]["index"]
            for i, e in enumerate(entries):
                _progress("importing frames", i, len(entries))
                objs = _import_gltf(os.path.join(directory, e["file"]))
                k = e["index"]
                empty = bpy.data.objects.new(f"frame_{k:05}", None)
                empty["frame"] = k
                empty["observer_time"] = e["observer_time"]
                for o in objs:
                    if o.type == "MESH" and o.parent is None:
                        o.parent = empty
                _key_visibility(empty, k + frame_offset, first + frame_offset, last + frame_offset)
                created += objs + [empty]
                result.frames.append((k, empty))
            _progress("importing frames", len(entries), len(entries))

    # One camera: the first `observer`; later copies (one per per-frame file) are removed.
    cameras = [o for o in created if o.type == "CAMERA"]
    if not cameras:
        raise ValueError(f"{directory}: the frames hold no observer camera")
    camera = cameras[0]
    for extra in cameras[1:]:
        created.remove(extra)
        bpy.data.objects.remove(extra, do_unlink=True)
    camera.name = "observer"
    camera["observer_beta"] = m["observer_beta"]
    result.camera = camera
    _relink(created, collection)

    # Every mesh emits its _RGB_HDR, a textured one its baked texture; the importer's own
    # unlit materials go.
    replaced = set()
    for o in created:
        if o.type == "MESH":
            mats = [s.material for s in o.material_slots if s.material]
            replaced.update(mats)
            image = next(
                (n.image for m in mats if m.node_tree for n in m.node_tree.nodes
                 if n.type == "TEX_IMAGE" and n.image is not None),
                None,
            )
            o.data.materials.clear()
            o.data.materials.append(texture_material(image) if image is not None else material)
    for mat in replaced:
        if mat is not material and mat.users == 0:
            bpy.data.materials.remove(mat)

    result.frames.sort(key=lambda f: f[0])
    fps, base = blender_fps(m["fps"])
    scene.render.fps, scene.render.fps_base = fps, base
    scene.frame_start = result.frames[0][0] + frame_offset
    scene.frame_end = result.frames[-1][0] + frame_offset
    scene.frame_set(scene.frame_start)
    scene.camera = camera
    scene.render.resolution_x, scene.render.resolution_y = m["camera"]["resolution"]
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.world = _black_world()
    scene["relexport"] = _idprop(
        {
            "scene": m["scene"],
            "generator": m.get("generator"),
            "c": m.get("c"),
            "fps": m["fps"],
            "frame_count": m.get("frame_count"),
            "time": m.get("time"),
            "effects": m.get("effects"),
            "tolerance": m.get("tolerance"),
            "observer_beta": m.get("observer_beta"),
            "fov_deg": m["camera"].get("fov_deg"),
            "source": result.source,
        }
    )
    return result


def visible_frame(result):
    """Index of the frame shown at the scene's current frame (None when none, ValueError if two)."""
    shown = [k for k, empty in result.frames if empty.matrix_world.to_scale()[0] > 0.5]
    if len(shown) > 1:
        raise ValueError(f"frames {shown} are all visible at frame {__import__('bpy').context.scene.frame_current}")
    return shown[0] if shown else None


def render_frames(directory, output, frames=None, size=None, samples=16, engine="CYCLES", source="auto",
                  keep_hue=False, blink_period=None):
    """Imports ``directory`` into an empty scene and renders frames to PNG files.

    ``output``: a .png file for a single frame, otherwise a folder that receives
    ``render_NNNNN.png``. ``frames``: inclusive (first, last), default all. ``size``: (w, h)
    instead of the scene's resolution (same vertical field of view). ``keep_hue``,
    ``blink_period``: see :func:`emission_material`. Cycles runs on the CPU
    with ``samples`` samples, no denoising and a fixed seed. Returns the written paths.
    """
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    result = import_sequence(directory, source=source, frames=frames if source == "frames" else None,
                             keep_hue=keep_hue, blink_period=blink_period)
    scene = bpy.context.scene
    wanted = [k for k, _ in result.frames if frames is None or frames[0] <= k <= frames[1]]
    if not wanted:
        raise ValueError(f"frames {frames[0]}..{frames[1]}: none of them is in the sequence")
    single = output.lower().endswith(".png")
    if single and len(wanted) != 1:
        raise ValueError(f"{output}: one .png file holds one frame, {len(wanted)} asked for (give a folder)")
    if size is not None:
        scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.engine = engine
    if engine == "CYCLES":
        scene.cycles.device = "CPU"
        scene.cycles.samples = samples
        scene.cycles.use_adaptive_sampling = False
        scene.cycles.use_denoising = False
        scene.cycles.seed = 0
    elif engine == "BLENDER_WORKBENCH":
        scene.display.shading.light = "FLAT"
        scene.display.shading.color_type = "ATTRIBUTE"
    scene.render.dither_intensity = 0.0
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.image_settings.color_depth = "8"
    if not single:
        os.makedirs(output, exist_ok=True)
    written = []
    for i, k in enumerate(wanted):
        _progress("rendering frames", i, len(wanted))
        scene.frame_set(k)
        path = output if single else os.path.join(output, f"render_{k:05}.png")
        scene.render.filepath = os.path.abspath(path)
        bpy.ops.render.render(write_still=True)
        written.append(path)
    _progress("rendering frames", len(wanted), len(wanted))
    return written
