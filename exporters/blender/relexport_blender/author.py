"""Author in Blender: a Blender scene → a relexport scene file and meshes → ``relexport export``
→ the frames imported back.

What relexport needs that Blender has no field for lives in two property groups (registered by
:func:`register_properties`): ``object.relativity`` on meshes, sun and point lamps and the camera
(velocity, motion, emission, light spectrum) and ``scene.relativity`` (c, time scale, effects,
accuracy, colour, ambient, the ``relexport`` binary). Everything else comes from Blender itself:

* **Axes.** Blender is Z-up, relexport (like glTF) Y-up: a Blender vector (x, y, z) is relexport's
  (x, z, −y) — the inverse of what Blender's glTF importer does, so imported frames land where
  the objects were modelled. Velocities and accelerations are given in Blender's world axes.
* **Meshes** are the evaluated meshes (modifiers applied), written as OBJ in the object's rest
  frame: local coordinates times the rotation and scale of its world matrix (so ``scale`` and
  ``rotation_deg`` are 1 and 0 in the scene file), the world translation as ``position``.
  ``albedo`` is the base colour of the first material's Principled BSDF, or the object's Betts'
  ``bands`` when its colour says so; an image feeding that base colour becomes ``texture``,
  copied beside the meshes and named relative to the scene file (the folder stands on its own).
* **Time**: Blender frame f is scene time f / fps × ``time_scale`` + ``time_offset``; ``[time]`` runs from the
  scene's first to its last frame, one relexport frame per Blender frame, at the render fps.
* **The observer** is the active camera: its position, its −Z axis as ``look`` and +Y as ``up``
  (and at each of its rotation keyframes as ``turns``), the vertical field of view from lens,
  sensor and fit, the render resolution (with its percentage).
* **Motion** ``ANIMATION``: the object's (or camera's) world location at each of its location
  keyframes becomes ``motion = { kind = "keyframes" }``; relexport refuses a path that reaches c
  and names the time (scene time = frame / fps × time scale).
* **Point lamps** become ``[[light]] kind = "point"``: parented to an exported mesh, they ride it
  (``attached_to``, ``offset`` from its origin at the first frame); else their own velocity,
  acceleration or location keyframes are their world line, as an object's. Power P becomes
  ``intensity = P / 4π`` (the irradiance at distance 1, as a sun's Strength is its irradiance).
* **Sun lamps** become ``[[light]]``: the direction towards the sun (its +Z axis), its strength
  as the intensity, the lamp's ``spectrum`` (blackbody at ``blackbody_k``, Rayleigh–Jeans or
  flat).
* **Clock hands** (``patterns``) become ``[[object.pattern]]``, their axis in world axes.
* **Spin** (``spin``, ``spin_axis``, ``spin_period``, ``spin_phase_deg``) becomes ``spin = { axis,
  period, phase_deg }``, the axis in world axes.
* **Rotation keyframes** of a mesh object (without ``spin``) become ``rotation_keys``: its world
  orientation at each keyframe, at the scene time of that frame read as the object's own proper
  time (a moving body's animation then runs slow in the world by γ, as time dilation says), the
  mesh written with its scale only. relexport slerps between keys (Blender's own interpolation
  between keys is drawn only where it is the same: one axis, linear).
* **Shape keys** animated on the timeline (their ``value`` keyframes) make the mesh a ``.glb``
  with one morph target per shape key (its offset from the reference key, in the rest frame)
  and a LINEAR weights animation keyed at those frames, in the object's proper time as above.
  The reference key's shape is the mesh (modifiers are not applied to a shape-keyed mesh).

The scene file is one dictionary (:func:`scene_dict`) written by tomli-w, the TOML writer
beside Python's ``tomllib`` (the extension carries its wheel), after a ``#:schema`` line naming
the schema copied beside it. The panels' limits, defaults and descriptions come from that schema
(``relexport schema``, shipped as :data:`SCHEMA_FILE`; :data:`PANEL_FIELDS` maps each field to
its scene key). Values are checked by relexport itself (``relexport check``) before anything runs
or changes in Blender, so a refused scene fails with the command line's own message.

**Export, change, export again**: the frames come back into a collection of their own
(:func:`import_authored`, marked :data:`AUTHORED`) on the Blender frames they were authored
from; authoring never reads that collection, keeps using the camera that was the observer, and
the next authored import replaces it.
"""

import json
import math
import os
import shutil
import struct
import subprocess

#: The effects of ``[effects]`` with relexport's defaults, in the order the scene file lists them.
EFFECTS = {"contraction": True, "light_delay": True, "doppler": True, "searchlight": True,
           "illumination_aberration": True, "shadows": True}

AXES_NOTE = "relexport (x, y, z) = Blender (x, z, -y)"

#: The scene file's JSON Schema (``relexport schema``), shipped with the add-on: the panel's
#: limits, defaults and descriptions come from it, and an authored scene names a copy of it.
SCHEMA_NAME = "scene.schema.json"
SCHEMA_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), SCHEMA_NAME)


AUTHORED = "relexport_authored"
"""The custom property that marks the collection an authored export was imported into: authoring
never reads its objects, and the next authored import replaces it."""


class AuthorError(ValueError):
    """The scene cannot be authored; the message is relexport's own where relexport refused it."""


def to_relexport(v):
    """A Blender world vector in relexport's axes."""
    return (float(v[0]), float(v[2]), -float(v[1]))


def to_blender(v):
    """A relexport vector in Blender's axes: (x, y, z) → (x, −z, y), the inverse of
    :func:`to_relexport`."""
    return (float(v[0]), -float(v[2]), float(v[1]))


def _fmt(x):
    return repr(float(x))


def _floats(v):
    """A vector as a list of Python floats (what the TOML writer writes as an array)."""
    return [float(x) for x in v]


def _quote(s):
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _settings(id_block):
    """The relexport property group of an object or scene, or None when not registered."""
    return getattr(id_block, "relativity", None)


def _get(settings, name, default):
    return default if settings is None else getattr(settings, name, default)


def scene_time(scene, frame):
    """Scene time of Blender frame ``frame``: frame / fps × the scene's time scale + its time
    offset (the scene time at frame 0)."""
    fps = scene.render.fps / scene.render.fps_base
    s = _settings(scene)
    return frame / fps * _get(s, "time_scale", 1.0) + _get(s, "time_offset", 0.0)


def vertical_fov_deg(camera_data, width, height):
    """The vertical field of view of a perspective camera, degrees (lens, sensor and fit)."""
    fit = camera_data.sensor_fit
    if fit == "AUTO":
        fit = "HORIZONTAL" if width >= height else "VERTICAL"
        size = camera_data.sensor_width
    else:
        size = camera_data.sensor_width if fit == "HORIZONTAL" else camera_data.sensor_height
    half = math.atan(size / (2.0 * camera_data.lens))
    if fit == "HORIZONTAL":
        half = math.atan(math.tan(half) * height / width)
    return math.degrees(2.0 * half)


def _albedo(obj):
    for slot in obj.material_slots:
        m = slot.material
        if m is None or not m.use_nodes:
            continue
        for node in m.node_tree.nodes:
            if node.type == "BSDF_PRINCIPLED":
                c = node.inputs["Base Color"].default_value
                return (c[0], c[1], c[2])
    return None


def _principled_source(obj, socket):
    """The node feeding input ``socket`` of the first Principled BSDF (of the object's first
    material using nodes) that has it linked, or None."""
    for slot in obj.material_slots:
        m = slot.material
        if m is None or not m.use_nodes:
            continue
        for node in m.node_tree.nodes:
            if node.type == "BSDF_PRINCIPLED" and node.inputs[socket].is_linked:
                return node.inputs[socket].links[0].from_node
    return None


def _texture(obj):
    """The image a textured object's first material feeds into its Principled base colour
    (directly, or multiplied by a colour in a Mix node): (the image, that colour or None), or
    None. An image without a file on disk is saved as PNG beside the meshes (see
    ``scene_text``)."""
    source = _principled_source(obj, "Base Color")
    factor = None
    if source is not None and source.type == "MIX" and getattr(source, "blend_type", "") == "MULTIPLY":
        factor = tuple(source.inputs[7].default_value[:3])
        linked = source.inputs[6].links
        source = linked[0].from_node if linked else None
    if source is not None and source.type == "TEX_IMAGE" and source.image is not None:
        return source.image, factor
    return None


def _emission_texture(obj):
    """The image a textured object's first material feeds into its Principled emission colour,
    or None (what ``build`` makes of an ``emission_texture``)."""
    source = _principled_source(obj, "Emission Color")
    if source is not None and source.type == "TEX_IMAGE" and source.image is not None:
        return source.image
    return None


def _texture_file(image, mesh_dir, name):
    """The image saved or copied into ``mesh_dir`` as ``name`` (plus its extension); returns the
    file name."""
    import bpy

    path = bpy.path.abspath(image.filepath) if image.filepath else ""
    if path and os.path.isfile(path):
        name = f"{name}{os.path.splitext(path)[1].lower()}"
        if os.path.abspath(path) != os.path.abspath(os.path.join(mesh_dir, name)):
            shutil.copyfile(path, os.path.join(mesh_dir, name))
        return name
    # A packed or generated image: saved as PNG.
    name = f"{name}.png"
    image.save_render(os.path.join(mesh_dir, name))
    return name


def _location_keys(obj, scene):
    """World locations at the frames of the object's location keyframes (sorted, distinct)."""
    anim = obj.animation_data
    if anim is None or anim.action is None:
        return []
    frames = set()
    for fc in _fcurves_of(anim.action):
        if fc.data_path == "location":
            frames.update(round(k.co[0]) for k in fc.keyframe_points)
    keys = []
    current = scene.frame_current
    for f in sorted(frames):
        scene.frame_set(f)
        keys.append((scene_time(scene, f), to_relexport(obj.matrix_world.translation)))
    scene.frame_set(current)
    return keys


def _fcurves_of(action):
    # Blender 4.4+ keeps f-curves in layered actions (slots, strips, channel bags).
    if hasattr(action, "fcurves") and len(action.fcurves) > 0:
        return list(action.fcurves)
    out = []
    for layer in getattr(action, "layers", []):
        for strip in layer.strips:
            for bag in getattr(strip, "channelbags", []):
                out.extend(bag.fcurves)
    return out


def unused_animation(scene):
    """What of the scene's animation relexport does not take, as messages: an object's scale
    keys, its rotation keys when it has ``spin`` (the camera's rotation keys become ``turns``,
    a mesh's ``rotation_keys``), and location keys on objects whose motion is not from their
    animation."""
    notes = []
    for o in sorted(scene.objects, key=lambda o: o.name):
        anim = o.animation_data
        if anim is None or anim.action is None or o.type not in ("MESH", "CAMERA") or is_imported(o):
            continue
        paths = {fc.data_path for fc in _fcurves_of(anim.action)}
        who = "the camera" if o == scene.camera else f"object {_quote(o.name)}"
        spinning = _get(_settings(o), "spin", False)
        turned = sorted(p for p in paths if (p.startswith("rotation") and o != scene.camera
                                             and spinning) or p == "scale")
        if turned:
            notes.append(f"{who}: {', '.join(turned)} keyframes are not used (its scale is fixed; "
                         "a spinning body turns by its spin)")
        if "location" in paths and _get(_settings(o), "motion", "INERTIAL") != "ANIMATION":
            notes.append(f"{who}: location keyframes are not used (its motion is not "
                         "\"Its animation\")")
    return notes


def _motion(obj, scene, owner):
    """The position/velocity/motion keys of an object or the observer."""
    s = _settings(obj)
    kind = _get(s, "motion", "INERTIAL")
    position = _floats(to_relexport(obj.matrix_world.translation))
    velocity = _floats(to_relexport(_get(s, "velocity", (0.0, 0.0, 0.0))))
    if kind == "INERTIAL":
        return {"position": position, "velocity": velocity}
    if kind == "ACCELERATED":
        acc = to_relexport(_get(s, "acceleration", (0.0, 0.0, 0.0)))
        start = to_relexport(_get(s, "start_velocity", (0.0, 0.0, 0.0)))
        return {"position": position, "motion": {
            "kind": "accelerated", "acceleration": _floats(acc), "start_velocity": _floats(start)}}
    keys = _location_keys(obj, scene)
    if len(keys) < 2:
        raise AuthorError(f"{owner}: motion from its animation needs at least two location keyframes")
    return {"motion": {"kind": "keyframes", "keys": [_floats((t, *p)) for t, p in keys]}}


def _lamp_place(lamp, objects, scene):
    """Where a point lamp is: riding the exported mesh it is parented to (``attached_to`` and
    its ``offset`` from the parent's origin, in relexport's axes, as at the first frame), else on
    its own world line (as an object's)."""
    parent = lamp.parent
    exported = {o.name for o in objects if o.type == "MESH" and _get(_settings(o), "include", True)}
    if parent is not None and parent.name in exported:
        offset = lamp.matrix_world.translation - parent.matrix_world.translation
        return {"attached_to": parent.name, "offset": _floats(to_relexport(offset))}
    return _motion(lamp, scene, f"lamp {lamp.name!r}")


def _turns(camera, scene):
    """``turns`` from the camera's rotation keyframes: look (−Z) and up (+Y) at each key, at
    the observer time of its frame ({} without any)."""
    anim = camera.animation_data
    if anim is None or anim.action is None:
        return {}
    frames = set()
    for fc in _fcurves_of(anim.action):
        if fc.data_path.startswith("rotation"):
            frames.update(round(k.co[0]) for k in fc.keyframe_points)
    if not frames:
        return {}
    keys = []
    current = scene.frame_current
    for f in sorted(frames):
        scene.frame_set(f)
        basis = camera.matrix_world.to_3x3()
        look = to_relexport(basis @ _vector((0.0, 0.0, -1.0)))
        up = to_relexport(basis @ _vector((0.0, 1.0, 0.0)))
        keys.append(_floats((scene_time(scene, f), *look, *up)))
    scene.frame_set(current)
    return {"turns": keys}


def _keyframe_frames(action, prefix):
    """The frames (sorted, distinct, sub-frames kept) of an action's keys on paths starting with
    ``prefix``."""
    if action is None:
        return []
    frames = set()
    for fc in _fcurves_of(action):
        if fc.data_path.startswith(prefix):
            frames.update(float(k.co[0]) for k in fc.keyframe_points)
    return sorted(frames)


def _set_frame(scene, f):
    whole = math.floor(f)
    scene.frame_set(int(whole), subframe=f - whole)


def rotation_keys(obj, scene):
    """``rotation_keys`` rows of a mesh object's rotation keyframes: (proper time, axis in
    relexport axes, angle in degrees) of its world orientation at each, or [] without any."""
    anim = obj.animation_data
    frames = _keyframe_frames(anim.action if anim else None, "rotation")
    if not frames or _get(_settings(obj), "spin", False):
        return []
    keys = []
    current = scene.frame_current
    for f in frames:
        _set_frame(scene, f)
        axis, angle = obj.matrix_world.decompose()[1].to_axis_angle()
        keys.append((scene_time(scene, f), to_relexport(axis), math.degrees(angle)))
    scene.frame_set(current)
    return keys


def _shape_animation(obj, scene):
    """A mesh object's animated shape keys: (the relative keys, [(proper time, weights)]) at
    the frames of their ``value`` keyframes, or None."""
    keys = obj.data.shape_keys if obj.type == "MESH" else None
    if keys is None or len(keys.key_blocks) < 2:
        return None
    anim = keys.animation_data
    frames = _keyframe_frames(anim.action if anim else None, "key_blocks")
    if not frames:
        return None
    blocks = [b for b in keys.key_blocks if b != keys.reference_key]
    current = scene.frame_current
    rows = []
    for f in frames:
        _set_frame(scene, f)
        rows.append((scene_time(scene, f), [b.value for b in blocks]))
    scene.frame_set(current)
    return blocks, rows


def morph_glb(name, positions, triangles, targets, target_names, rows):
    """A .glb of one mesh node ``name``: ``positions`` and ``triangles`` (vertex index triples),
    one morph target per entry of ``targets`` (each vertex's displacement) named by
    ``target_names``, and a LINEAR weights animation of ``rows`` (time, weights). Pure Python:
    :func:`write_morph_glb` and ``scripts/pulsing_star.py`` write their meshes with it."""
    import json
    import struct

    chunks, views, accessors = [], [], []

    def add(data, count, kind, component=5126, bounds=None):
        offset = sum(len(c) for c in chunks)
        chunks.append(data + b"\0" * (-len(data) % 4))
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(data)})
        acc = {"bufferView": len(views) - 1, "componentType": component, "count": count,
               "type": kind}
        if bounds is not None:
            acc["min"], acc["max"] = bounds
        accessors.append(acc)
        return len(accessors) - 1

    def vec3(values):
        return b"".join(struct.pack("<3f", *v) for v in values)

    lo = [min(p[i] for p in positions) for i in range(3)]
    hi = [max(p[i] for p in positions) for i in range(3)]
    position = add(vec3(positions), len(positions), "VEC3", bounds=(lo, hi))
    morphs = [{"POSITION": add(vec3(t), len(t), "VEC3")} for t in targets]
    indices = add(b"".join(struct.pack("<3I", *t) for t in triangles), 3 * len(triangles),
                  "SCALAR", component=5125)
    times = [t for t, _ in rows]
    time_acc = add(struct.pack(f"<{len(times)}f", *times), len(times), "SCALAR",
                   bounds=([min(times)], [max(times)]))
    weights = [w for _, ws in rows for w in ws]
    weight_acc = add(struct.pack(f"<{len(weights)}f", *weights), len(weights), "SCALAR")
    blob = b"".join(chunks)
    doc = {
        "asset": {"version": "2.0", "generator": "relexport_blender"},
        "scene": 0, "scenes": [{"nodes": [0]}],
        "nodes": [{"name": name, "mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": position}, "indices": indices,
                                    "targets": morphs}],
                    "weights": [0.0] * len(targets),
                    "extras": {"targetNames": list(target_names)}}],
        "animations": [{"channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}],
                        "samplers": [{"input": time_acc, "output": weight_acc,
                                      "interpolation": "LINEAR"}]}],
        "accessors": accessors, "bufferViews": views,
        "buffers": [{"byteLength": len(blob)}],
    }
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    header = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + 8 + len(blob))
    return (header + struct.pack("<II", len(text), 0x4E4F534A) + text
            + struct.pack("<II", len(blob), 0x004E4942) + blob)


def write_morph_glb(obj, basis, path, blocks, rows):
    """Writes a shape-keyed mesh as .glb (:func:`morph_glb`): the reference key's vertices and
    the mesh's triangles in the rest frame (``basis`` applied, relexport axes), one morph target
    per shape key in ``blocks`` and a LINEAR weights animation of ``rows`` (time, weights);
    returns the number of vertices."""
    mesh = obj.data
    reference = mesh.shape_keys.reference_key
    mesh.calc_loop_triangles()
    base = [to_relexport(basis @ d.co) for d in reference.data]
    targets = [[tuple(a - b for a, b in zip(to_relexport(basis @ k.co), p, strict=True))
                for k, p in zip(block.data, base, strict=True)] for block in blocks]
    triangles = [tuple(t.vertices) for t in mesh.loop_triangles]
    if basis.determinant() < 0.0:
        triangles = [(a, c, b) for a, b, c in triangles]
    with open(path, "wb") as f:
        f.write(morph_glb(obj.name, base, triangles, targets, [b.name for b in blocks], rows))
    return len(base)


def write_obj(obj, depsgraph, path, uvs=False, basis=None):
    """Writes the evaluated mesh of ``obj`` in its rest frame (rotation and scale applied,
    relexport axes; or ``basis`` instead) as OBJ; returns the number of vertices. With ``uvs``,
    its active UV map as
    ``vt`` too: one per vertex where every corner of a vertex has the same coordinates (the
    vertex order survives), else one per corner."""
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        basis = obj.matrix_world.to_3x3() if basis is None else basis
        mirrored = basis.determinant() < 0.0
        layer = mesh.uv_layers.active if uvs else None
        if uvs and layer is None:
            raise AuthorError(f"object {obj.name!r}: a texture but no UV map")
        with open(path, "w", encoding="utf-8") as f:
            f.write(f"# {obj.name}, evaluated, rest frame, {AXES_NOTE}\n")
            for v in mesh.vertices:
                f.write("v " + " ".join(_fmt(x) for x in to_relexport(basis @ v.co)) + "\n")
            corner_uv = None
            if layer is not None:
                per_vertex = {}
                for loop, uv in zip(mesh.loops, layer.data, strict=True):
                    per_vertex.setdefault(loop.vertex_index, set()).add(tuple(uv.uv))
                shared = all(len(c) == 1 for c in per_vertex.values())
                if shared:
                    for i in range(len(mesh.vertices)):
                        u, v = next(iter(per_vertex.get(i, {(0.0, 0.0)})))
                        f.write(f"vt {_fmt(u)} {_fmt(v)}\n")
                    corner_uv = [loop.vertex_index + 1 for loop in mesh.loops]
                else:
                    for uv in layer.data:
                        f.write(f"vt {_fmt(uv.uv[0])} {_fmt(uv.uv[1])}\n")
                    corner_uv = list(range(1, len(mesh.loops) + 1))
            for p in mesh.polygons:
                loops = list(p.loop_indices)
                if mirrored:
                    loops.reverse()
                refs = [str(mesh.loops[k].vertex_index + 1) for k in loops]
                if corner_uv is not None:
                    refs = [f"{r}/{corner_uv[k]}" for r, k in zip(refs, loops, strict=True)]
                f.write("f " + " ".join(refs) + "\n")
        return len(mesh.vertices)
    finally:
        evaluated.to_mesh_clear()


def scene_text(scene, mesh_dir, mesh_prefix="meshes"):
    """The relexport scene file of a Blender scene (:func:`scene_dict` through a TOML writer,
    after a ``#:schema`` line naming ``scene.schema.json`` beside it and a comment saying where
    it came from)."""
    import bpy
    import tomli_w

    data = scene_dict(scene, mesh_dir, mesh_prefix)
    source = os.path.basename(bpy.data.filepath) or "an unsaved file"
    return (f"#:schema ./{SCHEMA_NAME}\n"
            f"# Authored in Blender from {source}, scene {scene.name!r}; {AXES_NOTE}.\n"
            + tomli_w.dumps(data))


def scene_dict(scene, mesh_dir, mesh_prefix="meshes"):
    """The relexport scene of a Blender scene as one dictionary of the scene file's tables;
    writes each object's mesh into ``mesh_dir`` (named ``<mesh_prefix>/<object>.obj`` in it).
    Raises AuthorError for what cannot be expressed (no active camera, too few keyframes)."""
    import bpy
    from mathutils import Matrix

    s = _settings(scene)
    camera = observer_camera(scene)
    if camera is None or camera.type != "CAMERA":
        raise AuthorError(f"scene {scene.name!r}: no active camera (the observer)")
    fps = scene.render.fps / scene.render.fps_base
    r = scene.render
    width = max(1, round(r.resolution_x * r.resolution_percentage / 100))
    height = max(1, round(r.resolution_y * r.resolution_percentage / 100))
    basis = camera.matrix_world.to_3x3()
    look = to_relexport(basis @ _vector((0.0, 0.0, -1.0)))
    up = to_relexport(basis @ _vector((0.0, 1.0, 0.0)))
    data = {
        "name": scene.name,
        "c": float(_get(s, "c", 1.0)),
        "time": {
            "start": float(scene_time(scene, scene.frame_start)),
            "end": float(scene_time(scene, scene.frame_end)),
            "frames": scene.frame_end - scene.frame_start + 1,
            "fps": float(fps),
        },
        "observer": {
            **_motion(camera, scene, "observer"),
            "look": _floats(look),
            "up": _floats(up),
            **_turns(camera, scene),
            "fov_deg": float(vertical_fov_deg(camera.data, width, height)),
            "resolution": [width, height],
        },
        "effects": {effect: bool(_get(s, effect, default)) for effect, default in EFFECTS.items()},
    }
    if _get(s, "subdivide", True):
        unit = "tolerance_px" if _get(s, "tolerance_unit", "PIXELS") == "PIXELS" else "tolerance_arcmin"
        data["accuracy"] = {
            unit: float(_get(s, unit, 0.5 if unit == "tolerance_px" else 1.0)),
            "max_depth": int(_get(s, "max_depth", 12)),
            "max_triangles": int(_get(s, "max_triangles", 5_000_000)),
            "doppler_tolerance": float(_get(s, "doppler_tolerance", 0.05)),
            "topology": _get(s, "topology", "ADAPTIVE").lower(),
        }
    else:
        data["accuracy"] = {"subdivide": False}
    data["colour"] = {
        "model": _get(s, "colour_model", "SPECTRAL").lower(),
        "exposure": float(_get(s, "exposure", 1.0)),
        "shift_compress": float(_get(s, "shift_compress", 1.0)),
        "white_balance": "lights" if _get(s, "white_balance", False) else "none",
    }
    if _get(s, "use_ambient", False):
        data["ambient"] = {"intensity": float(_get(s, "ambient", 0.0))}
    depsgraph = bpy.context.evaluated_depsgraph_get()
    os.makedirs(mesh_dir, exist_ok=True)
    objects = sorted(
        (o for o in scene.objects
         if o.visible_get() and o.type in ("MESH", "LIGHT") and not is_imported(o)),
        key=lambda o: o.name,
    )
    lights, meshes = [], []
    for o in objects:
        os_ = _settings(o)
        if not _get(os_, "include", True):
            continue
        if o.type == "LIGHT":
            if o.data.type not in ("SUN", "POINT"):
                continue
            spectrum = _get(os_, "spectrum", "BLACKBODY")
            if spectrum == "BLACKBODY":
                spectrum = {"blackbody_k": float(_get(os_, "blackbody_k", 5800.0))}
            else:
                spectrum = spectrum.lower().replace("_", "-")
            if o.data.type == "SUN":
                towards = to_relexport(o.matrix_world.to_3x3() @ _vector((0.0, 0.0, 1.0)))
                light = {"direction": _floats(towards)}
                intensity = o.data.energy
            else:
                light = {"kind": "point", **_lamp_place(o, objects, scene)}
                intensity = o.data.energy / (4.0 * math.pi)
            lights.append({**light, "spectrum": spectrum, "intensity": float(intensity)})
            continue
        file = f"{o.name}.obj"
        bands = _get(os_, "colour", "MATERIAL") == "BANDS"
        texture = None if bands else _texture(o)
        glow = None if bands else _emission_texture(o)
        keyed = rotation_keys(o, scene)
        # A body with rotation keys is written unturned, the keys carrying its orientation.
        basis = Matrix.Diagonal(o.matrix_world.to_scale()) if keyed else None
        shape = _shape_animation(o, scene)
        if shape is not None:
            if texture is not None or glow is not None:
                raise AuthorError(f"object {o.name!r}: shape keys on a textured mesh are not "
                                  "written yet (remove the texture or the shape keys)")
            file = f"{o.name}.glb"
            write_morph_glb(o, basis if basis is not None else o.matrix_world.to_3x3(),
                            os.path.join(mesh_dir, file), *shape)
        else:
            write_obj(o, depsgraph, os.path.join(mesh_dir, file),
                      uvs=texture is not None or glow is not None, basis=basis)
        obj = {"name": o.name, "mesh": mesh_prefix + "/" + file,
               **_motion(o, scene, f"object {o.name!r}")}
        if bands:
            obj["bands"] = _floats(_get(os_, "bands", (0.5,) * 5))
        elif texture is not None:
            image, factor = texture
            # The image beside the meshes, named relative to the scene file, so that the
            # authored folder can be moved or shared whole.
            obj["texture"] = mesh_prefix + "/" + _texture_file(image, mesh_dir, o.name)
            if factor is not None:
                obj["albedo"] = _floats(factor)
        else:
            albedo = _albedo(o)
            if albedo is not None:
                obj["albedo"] = _floats(albedo)
        if glow is not None:
            obj["emission_texture"] = (mesh_prefix + "/"
                                       + _texture_file(glow, mesh_dir, f"{o.name}.emission"))
        if _get(os_, "emission_k", 0.0) > 0.0:
            obj["emission"] = {"blackbody_k": float(_get(os_, "emission_k", 0.0)),
                               "radiance": float(_get(os_, "radiance", 1.0))}
        if _get(os_, "spin", False):
            obj["spin"] = {"axis": _floats(to_relexport(_get(os_, "spin_axis", (0.0, 0.0, 1.0)))),
                           "period": float(_get(os_, "spin_period", 10.0)),
                           "phase_deg": float(_get(os_, "spin_phase_deg", 0.0))}
        if keyed:
            obj["rotation_keys"] = [_floats((t, *axis, angle)) for t, axis, angle in keyed]
        hands = [{"length": float(h.length), "width": float(h.width), "period": float(h.period),
                  "phase_deg": float(h.phase_deg), "axis": _floats(to_relexport(h.axis)),
                  "emission": {"blackbody_k": float(h.emission_k), "radiance": float(h.radiance)}}
                 for h in _get(os_, "patterns", [])]
        if hands:
            obj["pattern"] = hands
        meshes.append(obj)
    if lights:
        data["light"] = lights
    data["object"] = meshes
    return data


def _vector(v):
    from mathutils import Vector

    return Vector(v)


def find_binary(scene=None):
    """The ``relexport`` binary: the add-on's preference (Edit ▸ Preferences ▸ Add-ons), a path
    kept in an older .blend's scene settings, ``RELEXPORT_BINARY``, else on PATH."""
    given = [preferred_binary()]
    if scene is not None:
        given.append(_get(_settings(scene), "binary", ""))
    for candidate in (*given, os.environ.get("RELEXPORT_BINARY", "")):
        if candidate:
            if not os.path.isfile(candidate):
                raise AuthorError(f"relexport binary {candidate!r}: no such file")
            return candidate
    found = shutil.which("relexport")
    if found is None:
        raise AuthorError("relexport binary: not on PATH (set it in the add-on's preferences or "
                          "RELEXPORT_BINARY)")
    return found


def preferred_binary():
    """The binary path set in the add-on's preferences, or "" (also outside Blender and when the
    package runs from PYTHONPATH without being enabled)."""
    try:
        import bpy

        addon = bpy.context.preferences.addons.get(__package__)
    except (ImportError, AttributeError):
        return ""
    prefs = getattr(addon, "preferences", None)
    return getattr(prefs, "binary", "") or ""


_versions = {}


def binary_version(binary=None):
    """What ``relexport --version`` prints for the binary :func:`find_binary` finds (or
    ``binary``), remembered per path; AuthorError naming the binary when it cannot run."""
    binary = binary or find_binary()
    if binary not in _versions:
        try:
            run = subprocess.run([binary, "--version"], capture_output=True, text=True, timeout=20,
                                 check=False)
        except (OSError, subprocess.TimeoutExpired) as e:
            raise AuthorError(f"relexport binary {binary!r}: cannot run it ({e})") from e
        if run.returncode != 0 or not run.stdout.startswith("relexport"):
            raise AuthorError(f"relexport binary {binary!r}: `--version` did not answer as "
                              "relexport does")
        _versions[binary] = run.stdout.strip()
    return _versions[binary]


def is_imported(obj):
    """True for an object of an authored import (in a collection marked :data:`AUTHORED`)."""
    return any(c.get(AUTHORED) for c in obj.users_collection)


def observer_camera(scene):
    """The camera authoring reads as the observer: the active one, or — while the active camera
    is an authored import's observer — the camera that was active when that export was made."""
    camera = scene.camera
    if camera is not None and is_imported(camera):
        import bpy

        camera = bpy.data.objects.get(scene.get("relexport_observer", ""))
    return camera


def remove_authored(scene):
    """Removes every authored import from ``scene``: its collections, their objects and the
    meshes only they used."""
    import bpy

    for c in [c for c in scene.collection.children_recursive if c.get(AUTHORED)]:
        meshes = {o.data for o in c.objects if o.type == "MESH"}
        for o in list(c.objects):
            bpy.data.objects.remove(o, do_unlink=True)
        for m in meshes:
            if m.users == 0:
                bpy.data.meshes.remove(m)
        bpy.data.collections.remove(c)


def import_authored(scene, directory):
    """Imports the frames an authored export wrote into ``directory`` back into ``scene`` as the
    second click of Export should leave it: the previous authored import replaced, the frames in
    a collection of their own (:data:`AUTHORED`, never read by authoring) on the Blender frames
    they were authored from, the scene's frame range kept, and the observer camera active for
    rendering (the authoring camera remembered, :func:`observer_camera`). Returns the import."""
    from .importer import import_sequence

    observer = observer_camera(scene)
    start, end = scene.frame_start, scene.frame_end
    remove_authored(scene)
    result = import_sequence(directory, source="frames", frame_offset=start)
    result.collection[AUTHORED] = True
    scene.frame_start, scene.frame_end = start, end
    scene.frame_set(start)
    if observer is not None:
        scene["relexport_observer"] = observer.name
    return result


def _first_error(stderr):
    lines = [line for line in stderr.splitlines() if line.strip()]
    errors = [line for line in lines if line.startswith("error")]
    return (errors or lines or ["relexport failed"])[-1]


class ExportJob:
    """``relexport export`` of a Blender scene, running in the background: the scene file and
    meshes are written and checked first (AuthorError with relexport's message when it refuses
    them, and nothing starts), then the export runs while the caller polls it — the operator from
    a timer, :func:`author` in a loop — and may cancel it."""

    def __init__(self, scene, directory, binary=None, extra_args=()):
        import tempfile

        binary = binary or find_binary(scene)
        self.directory = directory
        source_dir = os.path.join(directory, "scene")
        text = scene_text(scene, os.path.join(source_dir, "meshes"))
        toml = os.path.join(source_dir, "scene.toml")
        with open(toml, "w", encoding="utf-8") as f:
            f.write(text)
        # The schema beside the scene: editors complete and check the authored file by it.
        shutil.copyfile(SCHEMA_FILE, os.path.join(source_dir, SCHEMA_NAME))
        check = subprocess.run([binary, "check", toml], capture_output=True, text=True)
        if check.returncode != 0:
            raise AuthorError(_with_frame(scene, _first_error(check.stderr)))
        self.total = scene.frame_end - scene.frame_start + 1
        for a in extra_args:
            # `--frames A..B` exports part of the scene: the count to wait for is that part's.
            if a.startswith("--frames="):
                a = a.split("=", 1)[1]
            if ".." in a:
                first, _, last = a.partition("..")
                if first.isdigit() and last.isdigit():
                    self.total = int(last) - int(first) + 1
        self._stderr = tempfile.TemporaryFile(mode="w+", encoding="utf-8")
        import time

        self.started = time.time()
        cmd = [binary, "export", toml, "-o", directory, "--replace", *extra_args]
        self.process = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=self._stderr)
        self.cancelled = False

    def done(self):
        """Frames this export has written so far (files from an earlier export in the folder
        do not count)."""
        return min(self.total, _frames_done(self.directory, self.started))

    def poll(self):
        """True once the export has finished; AuthorError with relexport's message if it failed
        (or was cancelled)."""
        code = self.process.poll()
        if code is None:
            return False
        if code != 0 or self.cancelled:
            raise AuthorError(self.message())
        return True

    def cancel(self):
        """Stops relexport (the frames it completed stay in the folder, listed in its
        sequence.json); nothing is imported."""
        if self.process.poll() is None:
            self.cancelled = True
            self.process.terminate()
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()

    def message(self):
        """What ended the export: that it was cancelled (and how far it got), else relexport's
        own message."""
        if self.cancelled:
            return (f"export cancelled after {self.done()} of {self.total} frame(s); the frames "
                    f"written stay in {self.directory}")
        self._stderr.seek(0)
        return _first_error(self._stderr.read())


def author(scene, directory, binary=None, progress=None, import_frames=True, extra_args=(),
           cancelled=None, interval=0.1):
    """Writes ``scene`` as ``directory/scene/scene.toml`` (meshes beside it), checks it with
    ``relexport check`` (nothing else happens when relexport refuses it: AuthorError with
    relexport's message), exports the frames into ``directory`` and, with ``import_frames``,
    imports them into a new collection. ``progress(done, total)`` is called every ``interval``
    seconds while frames are written; when ``cancelled()`` turns true relexport is stopped and
    AuthorError says so (nothing imported). Returns the import result (or None)."""
    import time

    job = ExportJob(scene, directory, binary=binary, extra_args=extra_args)
    try:
        while not job.poll():
            if progress is not None:
                progress(job.done(), job.total)
            if cancelled is not None and cancelled():
                job.cancel()
            time.sleep(interval)
    finally:
        job.cancel()
    if progress is not None:
        progress(job.total, job.total)
    if not import_frames:
        return None
    return import_authored(scene, directory)


def _with_frame(scene, message):
    """relexport names scene times ("at t = 0.5"); a keyframed path also gets its Blender frame."""
    import re

    m = re.search(r"motion\.keys: .* at t = (-?[0-9.eE+-]+)", message)
    if m is None:
        return message
    t = float(m.group(1)) - _get(_settings(scene), "time_offset", 0.0)
    fps = scene.render.fps / scene.render.fps_base
    frame = t / _get(_settings(scene), "time_scale", 1.0) * fps
    return f"{message} (Blender frame {frame:.6g})"


def _frames_done(directory, since):
    """Frame files in ``directory`` written at or after ``since`` (seconds since the epoch, to
    the whole second: some file systems keep no finer times)."""
    try:
        names = [n for n in os.listdir(directory) if n.startswith("frame_") and n.endswith(".glb")]
        return sum(1 for n in names if os.path.getmtime(os.path.join(directory, n)) >= math.floor(since))
    except OSError:
        return 0


def superluminal_message(owner, blender_velocity):
    """relexport's message for a velocity (Blender axes) that is not below c, else None."""
    b = to_relexport(blender_velocity)
    speed = math.sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2])
    if speed < 1.0:
        return None
    return (f"{owner}: velocity [{', '.join(repr(x) for x in b)}] has speed |β| = {speed!r}, "
            "which is not below the speed of light (velocities are fractions of c and need |β| < 1)")


_schema = None


def schema():
    """The scene file's JSON Schema shipped with the add-on (:data:`SCHEMA_FILE`)."""
    global _schema
    if _schema is None:
        with open(SCHEMA_FILE, encoding="utf-8") as f:
            _schema = json.load(f)
    return _schema


def _resolved(node):
    """A schema node with its reference followed, an array of tables' item taken and, of
    alternatives, the table."""
    root = schema()
    while True:
        if "$ref" in node:
            node = root["$defs"][node["$ref"].rsplit("/", 1)[1]]
        elif node.get("type") == "array" and "$ref" in node.get("items", {}):
            node = node["items"]
        elif "anyOf" in node:
            node = next(_resolved(a) for a in node["anyOf"] if "properties" in _resolved(a))
        else:
            return node


def choices(node):
    """The strings a schema node allows (its enum, or its named alternatives'), or None."""
    root = schema()
    while "$ref" in node and "enum" not in node:
        node = root["$defs"][node["$ref"].rsplit("/", 1)[1]]
    if "enum" in node:
        return node["enum"]
    return next((a["enum"] for a in node.get("anyOf", []) if "enum" in a), None)


def schema_property(path):
    """The schema of a scene key by its dotted path (``accuracy.max_depth``,
    ``object.spin.period``, ``light.spectrum.blackbody_k``)."""
    node = schema()
    for key in path.split("."):
        node = _resolved(node)["properties"][key]
    return node


#: The step inside an exclusive bound of the schema that a panel field stops at.
EXCLUSIVE_STEP = 1e-6

#: The panel fields that set a scene key, by property group: field → (its label, the key's dotted
#: path). Their labels are these; their limits, defaults and descriptions come from the schema
#: (:func:`from_schema`).
PANEL_FIELDS = {
    "RelexportSceneSettings": {
        "c": ("c", "c"),
        "contraction": ("Contraction", "effects.contraction"),
        "light_delay": ("Light delay", "effects.light_delay"),
        "doppler": ("Doppler colour", "effects.doppler"),
        "searchlight": ("Searchlight", "effects.searchlight"),
        "illumination_aberration": ("Illumination aberration", "effects.illumination_aberration"),
        "shadows": ("Shadows", "effects.shadows"),
        "subdivide": ("Subdivide", "accuracy.subdivide"),
        "tolerance_px": ("Tolerance (px)", "accuracy.tolerance_px"),
        "tolerance_arcmin": ("Tolerance (arcmin)", "accuracy.tolerance_arcmin"),
        "max_depth": ("Max depth", "accuracy.max_depth"),
        "max_triangles": ("Max triangles", "accuracy.max_triangles"),
        "doppler_tolerance": ("Doppler tolerance (ln D)", "accuracy.doppler_tolerance"),
        "topology": ("Topology", "accuracy.topology"),
        "colour_model": ("Colour", "colour.model"),
        "exposure": ("Exposure", "colour.exposure"),
        "shift_compress": ("Shift compress", "colour.shift_compress"),
        "white_balance": ("White balance to the lights", "colour.white_balance"),
        "ambient": ("Ambient intensity", "ambient.intensity"),
    },
    "RelexportObjectSettings": {
        "velocity": ("Velocity", "object.velocity"),
        "acceleration": ("Proper acceleration", "object.motion.acceleration"),
        "start_velocity": ("Start velocity", "object.motion.start_velocity"),
        "bands": ("Bands (IR, R, G, B, UV)", "object.bands"),
        "emission_k": ("Emission (K)", "object.emission.blackbody_k"),
        "radiance": ("Radiance", "object.emission.radiance"),
        "spectrum": ("Sun spectrum", "light.spectrum"),
        "blackbody_k": ("Temperature (K)", "light.spectrum.blackbody_k"),
        "spin_axis": ("Spin axis", "object.spin.axis"),
        "spin_period": ("Spin period", "object.spin.period"),
        "spin_phase_deg": ("Spin phase (°)", "object.spin.phase_deg"),
    },
    "RelexportPattern": {
        "length": ("Length", "object.pattern.length"),
        "width": ("Width", "object.pattern.width"),
        "period": ("Period", "object.pattern.period"),
        "phase_deg": ("Phase (°)", "object.pattern.phase_deg"),
        "axis": ("Axis", "object.pattern.axis"),
        "emission_k": ("Emission (K)", "object.pattern.emission.blackbody_k"),
        "radiance": ("Radiance", "object.pattern.emission.radiance"),
    },
}

#: Panel fields that hold a vector in Blender's world axes (the schema's in relexport's).
PANEL_BLENDER_AXES = {("RelexportObjectSettings", f) for f in
                      ("velocity", "acceleration", "start_velocity", "spin_axis")} | {
                      ("RelexportPattern", "axis")}


#: Panel fields whose lower limit is the panel's own: 0 K means "no emission" there.
PANEL_ZERO_MEANS_NONE = {("RelexportObjectSettings", "emission_k")}


def _f32_inward(x, up):
    """The single-precision number nearest ``x`` on its side of the bound (at least ``x`` when
    ``up``, else at most): Blender keeps float limits in single precision, and a limit rounded
    outward would let the panel take a value relexport refuses."""
    y = struct.unpack("<f", struct.pack("<f", x))[0]
    if (up and y < x) or (not up and y > x):
        bits = struct.unpack("<i", struct.pack("<f", y))[0]
        bits += 1 if (y > 0) == up else -1
        y = struct.unpack("<f", struct.pack("<i", bits))[0]
    return y


def _bounds(node):
    """(min, max) a panel field takes from a schema node (of a number or of an array's items)."""
    node = node.get("items", node) if node.get("type") == "array" else node
    low = node.get("minimum")
    if "exclusiveMinimum" in node:
        low = node["exclusiveMinimum"] + EXCLUSIVE_STEP
    high = node.get("maximum")
    if "exclusiveMaximum" in node:
        high = node["exclusiveMaximum"] - EXCLUSIVE_STEP
    if node.get("type") == "number":
        low = None if low is None else _f32_inward(low, up=True)
        high = None if high is None else _f32_inward(high, up=False)
    return low, high


def from_schema(group, field, note="", **own):
    """The keyword arguments of a panel field's property from the schema: its description (the
    key's, then ``note``), its limits and its default (``own`` overrides or adds, e.g. a default
    the schema leaves to the mesh)."""
    label, path = PANEL_FIELDS[group][field]
    node = schema_property(path)
    text = " ".join(node.get("description", "").split())
    kwargs = {"name": label, "description": f"{text} {note}".strip()}
    if node.get("type") in ("number", "integer", "array"):
        low, high = _bounds(node)
        if low is not None and (group, field) not in PANEL_ZERO_MEANS_NONE:
            kwargs["min"] = low
        if high is not None:
            kwargs["max"] = high
    if "default" in node and not isinstance(node["default"], str):
        default = node["default"]
        if (group, field) in PANEL_BLENDER_AXES:
            default = to_blender(default)
        kwargs["default"] = tuple(default) if isinstance(default, list) else default
    kwargs.update(own)
    return kwargs


#: How the README's table names each property group's panel.
PANEL_NAMES = {"RelexportSceneSettings": "scene", "RelexportObjectSettings": "object, lamp, camera",
               "RelexportPattern": "clock hand"}


def _shown(x):
    if isinstance(x, bool):
        return "on" if x else "off"
    if isinstance(x, float) and x.is_integer() and abs(x) < 1e15:
        return str(int(x)) if abs(x) < 1e6 else f"{x:g}"
    if isinstance(x, list):
        return "(" + ", ".join(_shown(v) for v in x) + ")"
    return f"{x:g}" if isinstance(x, float) else str(x)


def panel_table():
    """The Markdown table of the panel fields that set a scene key: the key, its default, range
    and description, all from the schema (the README carries it; a test keeps them in step)."""
    rows = ["| panel | field | scene key | default | range | meaning |", "|---|---|---|---|---|---|"]
    for group, fields in PANEL_FIELDS.items():
        for label, path in fields.values():
            node = schema_property(path)
            target = _resolved(node)
            bounds = target.get("items", target) if target.get("type") == "array" else target
            low = (f"> {_shown(bounds['exclusiveMinimum'])}" if "exclusiveMinimum" in bounds
                   else f"≥ {_shown(bounds['minimum'])}" if "minimum" in bounds else "")
            high = (f"< {_shown(bounds['exclusiveMaximum'])}" if "exclusiveMaximum" in bounds
                    else f"≤ {_shown(bounds['maximum'])}" if "maximum" in bounds else "")
            values = choices(node)
            span = ", ".join(v for v in (low, high) if v) or (
                " / ".join(f"`{v}`" for v in values) if values else "")
            default = node.get("default")
            text = " ".join(node.get("description", "").split()).replace("|", "\\|")
            rows.append(f"| {PANEL_NAMES[group]} | {label} | `{path}` | "
                        f"{'' if default is None else _shown(default)} | {span} | {text} |")
    return "\n".join(rows) + "\n"


def register_properties():
    """Registers ``object.relativity`` and ``scene.relativity`` (idempotent)."""
    import bpy
    from bpy.props import BoolProperty, EnumProperty, FloatProperty, FloatVectorProperty, StringProperty

    if hasattr(bpy.types.Object, "relativity") and hasattr(bpy.types.Scene, "relativity"):
        return

    def below_c(name):
        # The message relexport gives (scene rules), shown by the panel at once.
        def check(self, context):
            obj = self.id_data
            owner = "observer" if obj.type == "CAMERA" else f"object {_quote(obj.name)}"
            message = superluminal_message(owner, getattr(self, name))
            if message is not None:
                self["warning"] = message
            elif "warning" in self:
                del self["warning"]
        return check

    def sc(field, note="", **own):
        return from_schema("RelexportSceneSettings", field, note, **own)

    def obj(field, note="", **own):
        return from_schema("RelexportObjectSettings", field, note, **own)

    def pattern(field, note="", **own):
        return from_schema("RelexportPattern", field, note, **own)

    motions = [
        ("INERTIAL", "Inertial", "Constant velocity from the object's place"),
        ("ACCELERATED", "Accelerated", "Uniform proper acceleration from world time 0"),
        ("ANIMATION", "Its animation", "Keyframes at the object's location keyframes"),
    ]

    class RelexportPattern(bpy.types.PropertyGroup):
        """A clock hand of lit cells ([[object.pattern]]), in world axes through the object's origin."""

        length: FloatProperty(**pattern("length", default=1.0))
        width: FloatProperty(**pattern("width", default=0.2))
        period: FloatProperty(**pattern("period", default=8.0))
        phase_deg: FloatProperty(**pattern("phase_deg"))
        axis: FloatVectorProperty(size=3, **pattern("axis", "(Here in Blender's world axes.)"))
        emission_k: FloatProperty(**pattern("emission_k", default=6500.0))
        radiance: FloatProperty(**pattern("radiance"))

    class RelexportObjectSettings(bpy.types.PropertyGroup):
        include: BoolProperty(name="Include", default=True,
                              description="Export this object (mesh) or lamp (sun, point) to relexport")
        velocity: FloatVectorProperty(size=3, update=below_c("velocity"),
                                      **obj("velocity", "(Here in Blender's world axes.)"))
        motion: EnumProperty(name="Motion", items=motions, default="INERTIAL")
        acceleration: FloatVectorProperty(size=3, **obj(
            "acceleration", "(Here in Blender's world axes.)", default=(0.0, 0.0, 0.0)))
        start_velocity: FloatVectorProperty(size=3,
                                            update=below_c("start_velocity"), **obj(
                                                "start_velocity", "(Here in Blender's world axes.)"))
        colour: EnumProperty(name="Colour", default="MATERIAL", items=[
            ("MATERIAL", "Material albedo", "The base colour of the first material's Principled BSDF"),
            ("BANDS", "Betts' bands", "Five band reflectances: infrared, red, green, blue, ultraviolet")])
        bands: FloatVectorProperty(size=5, **obj("bands", default=(0.5,) * 5))
        emission_k: FloatProperty(**obj(
            "emission_k", "0 K: no emission.", default=0.0, min=0.0))
        radiance: FloatProperty(**obj("radiance"))
        spectrum: EnumProperty(default="BLACKBODY", **obj("spectrum"), items=[
            ("BLACKBODY", "Blackbody", "Planck's law at the temperature below"),
            ("RAYLEIGH_JEANS", "Rayleigh-Jeans", "relexport's default light"),
            ("FLAT", "Flat", "Equal energy per wavelength")])
        blackbody_k: FloatProperty(**obj("blackbody_k", default=5800.0))
        patterns: bpy.props.CollectionProperty(type=RelexportPattern, name="Clock hands")
        spin: BoolProperty(name="Spin", default=False,
                           description="The body turns rigidly about an axis through its origin (spin)")
        spin_axis: FloatVectorProperty(size=3, **obj(
            "spin_axis", "(Here in Blender's world axes; the right-hand rule gives the sense.)",
            default=(0.0, 0.0, 1.0)))
        spin_period: FloatProperty(**obj("spin_period", default=10.0))
        spin_phase_deg: FloatProperty(**obj("spin_phase_deg"))

    class RelexportSceneSettings(bpy.types.PropertyGroup):
        c: FloatProperty(**sc("c"))
        time_scale: FloatProperty(name="Time scale", default=1.0, min=1e-9,
                                  description="Scene time per second of Blender time")
        time_offset: FloatProperty(name="Time at frame 0", default=0.0,
                                   description="Scene time of Blender frame 0 (a scene may start "
                                               "before its frame 0, e.g. at t = -30)")
        contraction: BoolProperty(**sc("contraction"))
        light_delay: BoolProperty(**sc("light_delay"))
        doppler: BoolProperty(**sc("doppler"))
        searchlight: BoolProperty(**sc("searchlight"))
        illumination_aberration: BoolProperty(**sc("illumination_aberration"))
        shadows: BoolProperty(**sc("shadows"))
        subdivide: BoolProperty(**sc("subdivide"))
        tolerance_unit: EnumProperty(name="Tolerance in", default="PIXELS", items=[
            ("PIXELS", "Pixels", "tolerance_px: on the observer's image"),
            ("ARCMIN", "Arc minutes", "tolerance_arcmin: of the observer's view")])
        tolerance_px: FloatProperty(**sc("tolerance_px"))
        tolerance_arcmin: FloatProperty(**sc("tolerance_arcmin", default=1.0))
        max_depth: bpy.props.IntProperty(**sc("max_depth"))
        max_triangles: bpy.props.IntProperty(**sc("max_triangles"))
        doppler_tolerance: FloatProperty(**sc("doppler_tolerance"))
        topology: EnumProperty(default="ADAPTIVE", **sc("topology"), items=[
            ("ADAPTIVE", "Adaptive", "Each frame refined on its own"),
            ("FIXED", "Fixed", "One refinement for every frame")])
        colour_model: EnumProperty(items=[
            ("SPECTRAL", "Spectral", "Smits uplift, Planck and CIE tables"),
            ("BANDS", "Betts' bands", "Five bands, as Betts (1998)")], default="SPECTRAL",
            **sc("colour_model"))
        exposure: FloatProperty(**sc("exposure"))
        shift_compress: FloatProperty(**sc("shift_compress"))
        white_balance: BoolProperty(default=False, **sc("white_balance"))
        use_ambient: BoolProperty(name="Ambient", default=False,
                                  description="Set the ambient light (else relexport's default)")
        ambient: FloatProperty(**sc("ambient", default=0.0))
        binary: StringProperty(name="relexport binary", subtype="FILE_PATH", default="",
                               description="Read from older files only: the path now lives in "
                               "the add-on's preferences")

    for cls in (RelexportPattern, RelexportObjectSettings, RelexportSceneSettings):
        bpy.utils.register_class(cls)
    bpy.types.Object.relativity = bpy.props.PointerProperty(type=RelexportObjectSettings)
    bpy.types.Scene.relativity = bpy.props.PointerProperty(type=RelexportSceneSettings)
    _registered.extend((RelexportPattern, RelexportObjectSettings, RelexportSceneSettings))


_registered = []
"""The property-group classes :func:`register_properties` registered, for
:func:`unregister_properties`."""


def unregister_properties():
    """Removes ``object.relativity`` and ``scene.relativity`` and unregisters their property
    groups (what disabling the extension must undo)."""
    import bpy

    for owner in (bpy.types.Object, bpy.types.Scene):
        if hasattr(owner, "relativity"):
            del owner.relativity
    for cls in reversed(_registered):
        bpy.utils.unregister_class(cls)
    _registered.clear()
