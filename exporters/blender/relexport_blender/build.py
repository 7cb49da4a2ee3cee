"""A relexport scene file → a Blender scene to author from: the inverse of :mod:`.author`.

Every ``[[object]]`` becomes a mesh object (its mesh from ``relexport meshes``: builtins built,
files read, before scale and rotation), placed at ``position`` with its ``rotation_deg`` and
``scale`` as the object's transform, its ``albedo`` as a Principled BSDF base colour and the rest
(velocity, accelerated motion, emission, clock hands) in its ``relativity`` settings. The observer
becomes the active camera (position, ``look``/``up``, vertical field of view, resolution, velocity
or accelerated motion), every distant ``[[light]]`` a sun lamp and every point lamp a point
light (power 4π × intensity; parented to the object it rides at its offset), and ``[time]``, ``[effects]``,
``[accuracy]``, ``[colour]``, ``[ambient]`` and ``c`` the scene's settings. Authoring the result
(:func:`.author.author`) writes the same scene again, up to Blender's single-precision storage.

``rotation_keys`` become rotation keyframes (quaternions, linear) and a mesh's morph targets
shape keys with their ``value`` keyframed (linear), each key at the Blender frame whose scene
time is the key's proper time — the inverse of what ``author`` reads.

The file is read as relexport's normalized form (``relexport check --json``: relexport checks
it and writes out every default), so this module carries no defaults of its own.

Not expressible in the panel (refused with the key named): keyframed motions, turning cameras
and meshes with their own normals.
"""

import json
import math
import os
import subprocess

from .author import EFFECTS, AuthorError, find_binary, register_properties, to_blender

#: The sensor height of the cameras ``build`` makes (vertical fit), millimetres.
SENSOR_MM = 24.0


def _euler_xyz_deg(angles):
    """relexport's rotation_deg as a matrix (relexport axes): Rz · Ry · Rx."""
    from mathutils import Matrix

    x, y, z = (math.radians(a) for a in angles)
    return Matrix.Rotation(z, 3, "Z") @ Matrix.Rotation(y, 3, "Y") @ Matrix.Rotation(x, 3, "X")


def _to_blender_matrix(m):
    """A linear map in relexport axes as the same map in Blender axes (A · M · A⁻¹)."""
    from mathutils import Matrix

    a = Matrix(((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0)))
    return a @ m @ a.inverted()


def _look_up_rotation(look, up):
    """The camera rotation (Blender axes) whose −Z is ``look`` and whose +Y is ``up`` made
    perpendicular to it."""
    from mathutils import Matrix, Vector

    back = -Vector(to_blender(look)).normalized()
    right = Vector(to_blender(up)).cross(back).normalized()
    true_up = back.cross(right)
    return Matrix((right, true_up, back)).transposed()


def _refuse(where, what):
    raise AuthorError(f"{where}: {what} cannot be built in Blender by relexport_blender")


def _read_obj(path):
    """Vertices, vertex colours (or None), triangles, whether it has normals, and texture
    coordinates (OBJ's, v up, or None) with each face corner's index into them, of a file
    ``relexport meshes`` wrote."""
    verts, colors, faces, normals, uvs, corners = [], [], [], False, [], []
    with open(path, encoding="utf-8") as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                verts.append(tuple(float(x) for x in parts[1:4]))
                if len(parts) >= 7:
                    colors.append(tuple(float(x) for x in parts[4:7]))
            elif parts[0] == "vn":
                normals = True
            elif parts[0] == "vt":
                uvs.append((float(parts[1]), float(parts[2])))
            elif parts[0] == "f":
                refs = [p.split("/") for p in parts[1:]]
                faces.append(tuple(int(r[0]) - 1 for r in refs))
                if uvs:
                    corners.extend(int(r[1]) - 1 for r in refs)
    colors = colors if len(colors) == len(verts) and colors else None
    return verts, colors, faces, normals, (uvs, corners) if uvs else None


def _texture_material(name, image_path, albedo, emission_path=None):
    """A material whose Principled base colour is the image at ``image_path`` (what ``author``
    writes back as the object's ``texture``; None: ``albedo`` alone) and whose emission colour
    is the image at ``emission_path`` at strength 1 (its ``emission_texture``); an ``albedo``
    multiplies the base colour."""
    import bpy

    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nodes, links = m.node_tree.nodes, m.node_tree.links
    bsdf = next(n for n in nodes if n.type == "BSDF_PRINCIPLED")
    if emission_path is not None:
        glow = nodes.new("ShaderNodeTexImage")
        glow.image = bpy.data.images.load(emission_path, check_existing=True)
        glow.location = (-600, -100)
        links.new(glow.outputs["Color"], bsdf.inputs["Emission Color"])
        bsdf.inputs["Emission Strength"].default_value = 1.0
    if image_path is None:
        if albedo is not None:
            bsdf.inputs["Base Color"].default_value = (*albedo, 1.0)
        return m
    tex = nodes.new("ShaderNodeTexImage")
    tex.image = bpy.data.images.load(image_path, check_existing=True)
    tex.location = (-600, 300)
    colour = tex.outputs["Color"]
    if albedo is not None:
        mix = nodes.new("ShaderNodeMix")
        mix.data_type, mix.blend_type = "RGBA", "MULTIPLY"
        mix.inputs["Factor"].default_value = 1.0
        links.new(colour, mix.inputs[6])
        mix.inputs[7].default_value = (*albedo, 1.0)
        colour = mix.outputs[2]
    links.new(colour, bsdf.inputs["Base Color"])
    return m


def _material(name, albedo):
    import bpy

    m = bpy.data.materials.new(name)
    m.use_nodes = True
    bsdf = next(n for n in m.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    bsdf.inputs["Base Color"].default_value = (*albedo, 1.0)
    return m


def _set_motion(settings, spec, where):
    """An object's or the observer's velocity or accelerated motion (of a normalized scene)
    into its settings."""
    motion = spec.get("motion", {"kind": "inertial"})
    kind = motion["kind"].strip()
    if kind == "inertial":
        settings.motion = "INERTIAL"
        settings.velocity = to_blender(spec["velocity"])
        return
    if kind != "accelerated":
        _refuse(where, f"motion of kind {kind!r}")
    settings.motion = "ACCELERATED"
    settings.acceleration = to_blender(motion["acceleration"])
    settings.start_velocity = to_blender(motion["start_velocity"])


def normalized_scene(toml_path, binary):
    """The scene file at ``toml_path`` in relexport's normalized form (``relexport check
    --json``: its tables with every default written out), checked by relexport on the way."""
    checked = subprocess.run([binary, "check", "--json", toml_path], capture_output=True, text=True)
    if checked.returncode != 0:
        raise AuthorError(checked.stderr.strip().splitlines()[-1] if checked.stderr.strip()
                          else "relexport check failed")
    return json.loads(checked.stdout)


def _frame_of(scene, t):
    """The (fractional) Blender frame whose scene time is ``t`` (the inverse of
    :func:`.author.scene_time`)."""
    fps = scene.render.fps / scene.render.fps_base
    s = scene.relativity
    return (t - s.time_offset) / s.time_scale * fps


def _linear(id_block):
    """Every keyframe of ``id_block``'s action made linear."""
    from .author import _fcurves_of

    anim = id_block.animation_data
    for fc in _fcurves_of(anim.action) if anim and anim.action else []:
        for k in fc.keyframe_points:
            k.interpolation = "LINEAR"


def _rotation_keys(obj, scene, keys, rest):
    """``rotation_keys`` as the object's quaternion keyframes: each key's rotation (Blender
    axes) after ``rest``, the object's own rotation from ``rotation_deg``."""
    from mathutils import Quaternion, Vector

    obj.rotation_mode = "QUATERNION"
    for t, ax, ay, az, angle in keys:
        turn = Quaternion(Vector(to_blender((ax, ay, az))).normalized(), math.radians(angle))
        obj.rotation_quaternion = turn @ rest
        obj.keyframe_insert("rotation_quaternion", frame=_frame_of(scene, t))
    _linear(obj)


def _shape_keys(obj, scene, morph):
    """A mesh's morph targets (``relexport meshes``' JSON) as shape keys, their weights keyed
    at the frames of the animation's times."""
    obj.shape_key_add(name="Basis", from_mix=False)
    basis = [v.co.copy() for v in obj.data.vertices]
    weights = morph["weights"]
    blocks = []
    for i, target in enumerate(morph["displacements"]):
        block = obj.shape_key_add(name=f"target {i}", from_mix=False)
        for point, rest, d in zip(block.data, basis, target, strict=True):
            point.co = rest + type(rest)(to_blender(d))
        values = [w[i] for w in weights]
        block.slider_min = min(-10.0, *values)
        block.slider_max = max(10.0, *values)
        blocks.append(block)
    for t, row in zip(morph["times"], weights, strict=True):
        for block, w in zip(blocks, row, strict=True):
            block.value = w
            block.keyframe_insert("value", frame=_frame_of(scene, t))
    _linear(obj.data.shape_keys)


def build(toml_path, binary=None, mesh_dir=None, scene=None):
    """Builds the scene file at ``toml_path`` into ``scene`` (default: the current one); the
    meshes go to ``mesh_dir`` (default: a ``meshes`` folder beside where Blender can read them,
    next to the scene file's name with ``.meshes``). Returns the Blender scene."""
    import bpy
    from mathutils import Matrix, Vector

    register_properties()
    scene = scene or bpy.context.scene
    binary = binary or find_binary(scene)
    data = normalized_scene(toml_path, binary)
    mesh_dir = mesh_dir or os.path.splitext(os.path.abspath(toml_path))[0] + ".meshes"
    listed = subprocess.run([binary, "meshes", toml_path, "-o", mesh_dir],
                            capture_output=True, text=True)
    if listed.returncode != 0:
        raise AuthorError(listed.stderr.strip().splitlines()[-1] if listed.stderr.strip()
                          else "relexport meshes failed")
    files = [line.split("\t", 1)[0] for line in listed.stdout.splitlines() if line.strip()]

    s = scene.relativity
    scene.name = data["name"]
    s.c = data["c"]
    # Time: frames 0..frames−1, scene time = frame / fps × time_scale + time_offset.
    t = data["time"]
    frames, fps = int(t["frames"]), float(t["fps"])
    start, end = float(t["start"]), float(t["end"])
    scene.render.fps = max(1, round(fps))
    scene.render.fps_base = scene.render.fps / fps
    scene.frame_start, scene.frame_end = 0, frames - 1
    s.time_offset = start
    s.time_scale = (end - start) / (frames - 1) * fps if frames > 1 and end != start else 1.0

    for key in EFFECTS:
        setattr(s, key, bool(data["effects"][key]))
    acc = data["accuracy"]
    s.subdivide = bool(acc["subdivide"])
    if "tolerance_arcmin" in acc:
        s.tolerance_unit, s.tolerance_arcmin = "ARCMIN", acc["tolerance_arcmin"]
    else:
        s.tolerance_unit, s.tolerance_px = "PIXELS", acc["tolerance_px"]
    s.max_depth = acc["max_depth"]
    s.max_triangles = acc["max_triangles"]
    s.doppler_tolerance = acc["doppler_tolerance"]
    s.topology = acc["topology"].upper()
    col = data["colour"]
    s.colour_model = col["model"].upper()
    s.exposure = col["exposure"]
    s.shift_compress = col["shift_compress"]
    s.white_balance = col["white_balance"] == "lights"
    # The normalized scene states its ambient light; the panel sets it only where it is not
    # relexport's default (1 without lights, else 0), which then follows the lamps added in Blender.
    s.ambient = data["ambient"]["intensity"]
    s.use_ambient = s.ambient != (0.0 if data.get("light") else 1.0)

    # The observer: the active camera.
    o = data["observer"]
    if "turns" in o:
        _refuse("observer", "turns")
    cam_data = bpy.data.cameras.new("observer")
    cam_data.sensor_fit = "VERTICAL"
    cam_data.sensor_height = SENSOR_MM
    cam_data.lens = SENSOR_MM / (2.0 * math.tan(math.radians(o["fov_deg"]) / 2.0))
    cam_data.clip_end = 1e6
    camera = bpy.data.objects.new("observer", cam_data)
    scene.collection.objects.link(camera)
    rotation = _look_up_rotation(o["look"], o["up"])
    camera.matrix_world = Matrix.Translation(Vector(to_blender(o["position"]))) @ rotation.to_4x4()
    _set_motion(camera.relativity, o, "observer")
    scene.camera = camera
    width, height = o["resolution"]
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100

    riders = []
    for i, light in enumerate(data.get("light", [])):
        point = light["kind"].strip() == "point"
        lamp_data = bpy.data.lights.new(f"light {i}", "POINT" if point else "SUN")
        intensity = light["intensity"]
        lamp_data.energy = intensity * 4.0 * math.pi if point else intensity
        lamp = bpy.data.objects.new(f"light {i:03}", lamp_data)
        scene.collection.objects.link(lamp)
        if not point:
            towards = Vector(to_blender(light["direction"])).normalized()
            lamp.matrix_world = Vector((0.0, 0.0, 1.0)).rotation_difference(towards).to_matrix().to_4x4()
        elif "attached_to" in light:
            riders.append((lamp, light["attached_to"], light["offset"]))
        else:
            _set_motion(lamp.relativity, light, f"light {i + 1}")
            lamp.matrix_world = Matrix.Translation(Vector(to_blender(light["position"])))
        spectrum = light["spectrum"]
        if isinstance(spectrum, dict):
            lamp.relativity.spectrum = "BLACKBODY"
            lamp.relativity.blackbody_k = spectrum["blackbody_k"]
        else:
            lamp.relativity.spectrum = spectrum.upper().replace("-", "_")

    for i, spec in enumerate(data.get("object", [])):
        name = spec["name"]
        where = f"object {name!r}"
        verts, colors, faces, normals, uvs = _read_obj(files[i])
        if normals:
            _refuse(where, "a mesh with its own normals")
        mesh = bpy.data.meshes.new(name)
        mesh.from_pydata([to_blender(v) for v in verts], [], faces)
        if uvs is not None:
            layer = mesh.uv_layers.new(name="UVMap")
            coords, corners = uvs
            for loop, k in zip(layer.data, corners, strict=True):
                loop.uv = coords[k]
        if colors is not None:
            attr = mesh.color_attributes.new("Col", "FLOAT_COLOR", "POINT")
            for c, value in zip(attr.data, colors, strict=True):
                c.color = (*value, 1.0)
        obj = bpy.data.objects.new(name, mesh)
        scene.collection.objects.link(obj)
        scale = spec["scale"]
        if isinstance(scale, (int, float)):
            scale = (scale, scale, scale)
        linear = _to_blender_matrix(_euler_xyz_deg(spec["rotation_deg"]) @ Matrix.Diagonal(Vector(scale)))
        _set_motion(obj.relativity, spec, f"object {name!r}")
        obj.matrix_world = Matrix.Translation(Vector(to_blender(spec["position"]))) @ linear.to_4x4()
        # Textures named by the scene, else the mesh file's own (`relexport meshes` writes them
        # beside the OBJ).
        here = os.path.dirname(os.path.abspath(toml_path))
        stem = os.path.splitext(files[i])[0]
        image = (os.path.join(here, spec["texture"]) if "texture" in spec
                 else stem + ".png" if os.path.isfile(stem + ".png") else None)
        glow = (os.path.join(here, spec["emission_texture"]) if "emission_texture" in spec
                else stem + ".emission.png" if os.path.isfile(stem + ".emission.png") else None)
        if image is not None or glow is not None:
            obj.data.materials.append(_texture_material(name, image, spec.get("albedo"), glow))
        elif "albedo" in spec:
            obj.data.materials.append(_material(name, spec["albedo"]))
        r = obj.relativity
        if "bands" in spec:
            r.colour, r.bands = "BANDS", spec["bands"]
        emission = spec.get("emission")
        if emission is not None:
            r.emission_k = emission["blackbody_k"]
            r.radiance = emission["radiance"]
        if "rotation_keys" in spec:
            rest = linear.to_4x4().decompose()[1]
            _rotation_keys(obj, scene, spec["rotation_keys"], rest)
        morph_file = os.path.splitext(files[i])[0] + ".morph.json"
        if os.path.isfile(morph_file):
            with open(morph_file, encoding="utf-8") as f:
                _shape_keys(obj, scene, json.load(f))
        spin = spec.get("spin")
        if spin is not None:
            r.spin = True
            r.spin_axis = to_blender(spin["axis"])
            r.spin_period = spin["period"]
            r.spin_phase_deg = spin["phase_deg"]
        for p in spec.get("pattern", []):
            hand = r.patterns.add()
            hand.length, hand.width, hand.period = p["length"], p["width"], p["period"]
            hand.phase_deg = p["phase_deg"]
            hand.axis = to_blender(p["axis"])
            hand.emission_k = p["emission"]["blackbody_k"]
            hand.radiance = p["emission"]["radiance"]
    # Headlights ride their objects: parented, at their offset from the object's origin.
    for lamp, name, offset in riders:
        carrier = bpy.data.objects[name]
        lamp.parent = carrier
        lamp.matrix_world = Matrix.Translation(carrier.matrix_world.translation
                                               + Vector(to_blender(offset)))
    return scene
