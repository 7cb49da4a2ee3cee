#!/usr/bin/env python3
"""pyvista's off-screen render of an exported .glb, the peer `relexport bench` times the preview
rasterizer against. Loads the frame, points a camera like the observer's (origin, looking along
-z, the given vertical field of view) on a black background, renders once (the first image, what a
user waits for), then re-renders REPEATS times. Writes the first image's coverage (255 where any
channel is above the background, else 0) as a grey PNG to MASK, so the bench can check that the
object was drawn. Prints one JSON line: {"first_s": ..., "median_s": ..., "pyvista": ..., "vtk": ...}
(first_s from the start of the script, imports included).

usage: peer_pyvista.py FRAME.glb WIDTH HEIGHT FOV_DEG REPEATS MASK.png
"""
import time

STARTED = time.perf_counter()

import json  # noqa: E402
import sys  # noqa: E402

import imageio.v3 as iio  # noqa: E402
import numpy as np  # noqa: E402
import pyvista as pv  # noqa: E402
import vtk  # noqa: E402


def main():
    path, width, height, fov, repeats, mask = (sys.argv[1], int(sys.argv[2]), int(sys.argv[3]),
                                               float(sys.argv[4]), int(sys.argv[5]), sys.argv[6])
    pv.OFF_SCREEN = True
    data = pv.read(path)
    plotter = pv.Plotter(off_screen=True, window_size=(width, height))
    plotter.background_color = "black"
    plotter.add_mesh(data)
    plotter.camera.position = (0.0, 0.0, 0.0)
    plotter.camera.focal_point = (0.0, 0.0, -1.0)
    plotter.camera.up = (0.0, 1.0, 0.0)
    plotter.camera.view_angle = fov
    plotter.render()
    first = plotter.screenshot(return_img=True)
    first_s = time.perf_counter() - STARTED
    iio.imwrite(mask, np.where(first.max(axis=2) > 0, 255, 0).astype(np.uint8))
    times = []
    for _ in range(repeats):
        plotter.camera.azimuth = 0.0  # mark the scene modified so every render really draws
        plotter.ren_win.Modified()
        t0 = time.perf_counter()
        plotter.render()
        plotter.screenshot(return_img=True)
        times.append(time.perf_counter() - t0)
    times.sort()
    print(json.dumps({"first_s": first_s, "median_s": times[len(times) // 2] if times else None,
                      "pyvista": pv.__version__, "vtk": vtk.vtkVersion.GetVTKVersion()}))
    plotter.close()


if __name__ == "__main__":
    main()
