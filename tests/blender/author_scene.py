"""Builds a scene to author in Blender (headless bpy) and saves it, for tests/blender.rs:

    python author_scene.py OUT.blend [--superluminal] --report REPORT.json

A cube moving at 0.8c (Principled base colour), a sphere accelerating from 0.5c, an animated
cone (location keys at frames 0 and 24, at 24 fps: 0.4c), a sun lamp of strength 2 at 4500 K, the
a second sun "sky" (strength 0.5, Rayleigh-Jeans, tilted 45° about X), a clock hand on the ball
facing the camera; the active camera looking along +Y with velocity 0.3c along +Y; render 320×180, frames 0..6.
``--superluminal`` gives the cube 1.2c, ``--fast-cone`` the cone 30c. The report holds what the
Relativity panel would show for the cube's velocity (relexport's message for |β| >= 1, else
null).
"""
import argparse
import json
import math
import os
import sys

import bpy

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "exporters", "blender"))
from relexport_blender.author import register_properties  # noqa: E402


def main():
    p = argparse.ArgumentParser()
    p.add_argument("blend")
    p.add_argument("--superluminal", action="store_true")
    p.add_argument("--fast-cone", action="store_true", help="the cone covers 30 units in 24 frames")
    p.add_argument("--turning-camera", action="store_true", help="the camera has rotation keys")
    p.add_argument("--report", required=True)
    a = p.parse_args()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    register_properties()
    scene = bpy.context.scene
    scene.relativity.subdivide = False
    scene.render.fps = 24
    scene.render.fps_base = 1.0
    scene.frame_start, scene.frame_end = 0, 6
    scene.render.resolution_x, scene.render.resolution_y = 320, 180
    scene.render.resolution_percentage = 100

    bpy.ops.mesh.primitive_cube_add(size=2.0, location=(-3.0, 14.0, 0.5))
    cube = bpy.context.object
    cube.name = "box"
    cube.rotation_euler = (0.0, 0.0, math.radians(30.0))
    m = bpy.data.materials.new("red")
    m.use_nodes = True
    m.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0.8, 0.2, 0.1, 1.0)
    cube.data.materials.append(m)
    cube.relativity.velocity = (1.2, 0.0, 0.0) if a.superluminal else (0.8, 0.0, 0.0)

    bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0, segments=16, ring_count=8, location=(3.0, 16.0, 0.0))
    ball = bpy.context.object
    ball.name = "ball"
    ball.relativity.motion = "ACCELERATED"
    ball.relativity.acceleration = (-0.2, 0.0, 0.0)
    ball.relativity.start_velocity = (0.5, 0.0, 0.0)
    hand = ball.relativity.patterns.add()
    hand.length, hand.width, hand.period, hand.phase_deg = 1.2, 0.6, 0.2, 20.0
    hand.axis = (0.0, -1.0, 0.0)
    hand.emission_k, hand.radiance = 6500.0, 2.0

    bpy.ops.mesh.primitive_cone_add(radius1=0.8, depth=1.5, location=(-0.2, 12.0, -1.0))
    cone = bpy.context.object
    cone.name = "cone"
    cone.relativity.motion = "ANIMATION"
    cone.keyframe_insert("location", frame=0)
    cone.location = (30.0, 12.0, -1.0) if a.fast_cone else (0.2, 12.0, -1.0)
    cone.keyframe_insert("location", frame=24)

    bpy.ops.object.light_add(type="SUN", location=(0.0, 0.0, 10.0))
    sun = bpy.context.object
    sun.name = "sun"
    sun.data.energy = 2.0
    sun.relativity.blackbody_k = 4500.0

    bpy.ops.object.light_add(type="SUN", location=(0.0, 0.0, 10.0), rotation=(math.radians(45.0), 0.0, 0.0))
    sky = bpy.context.object
    sky.name = "sky"
    sky.data.energy = 0.5
    sky.relativity.spectrum = "RAYLEIGH_JEANS"

    bpy.ops.object.camera_add(location=(0.0, 0.0, 0.5), rotation=(math.radians(90.0), 0.0, 0.0))
    cam = bpy.context.object
    cam.name = "eye"
    cam.data.lens = 35.0
    cam.relativity.velocity = (0.0, 0.3, 0.0)
    scene.camera = cam
    if a.turning_camera:
        cam.keyframe_insert("rotation_euler", frame=0)
        cam.rotation_euler.z = math.radians(10.0)
        cam.keyframe_insert("rotation_euler", frame=6)

    scene.frame_set(0)
    bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(a.blend))
    warning = cube.relativity.get("warning")
    with open(a.report, "w", encoding="utf-8") as f:
        json.dump({"warning": warning}, f)


if __name__ == "__main__":
    main()
