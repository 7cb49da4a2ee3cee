#!/usr/bin/env python3
"""pyvista's off-screen render of an exported .glb, the peer `relexport bench` times the preview
rasterizer against. Loads the frame, points a camera like the observer's (origin, looking along
-z, the given vertical field of view) and renders REPEATS times at WIDTHxHEIGHT after one
warm-up render. Prints one JSON line: {"median_s": ..., "pyvista": ..., "vtk": ...}.

usage: peer_pyvista.py FRAME.glb WIDTH HEIGHT FOV_DEG REPEATS
"""
import json
import sys
import time

import pyvista as pv
import vtk


def main():
    path, width, height, fov, repeats = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4]), int(sys.argv[5])
    pv.OFF_SCREEN = True
    data = pv.read(path)
    plotter = pv.Plotter(off_screen=True, window_size=(width, height))
    plotter.add_mesh(data)
    plotter.camera.position = (0.0, 0.0, 0.0)
    plotter.camera.focal_point = (0.0, 0.0, -1.0)
    plotter.camera.up = (0.0, 1.0, 0.0)
    plotter.camera.view_angle = fov
    plotter.render()
    times = []
    for _ in range(repeats):
        plotter.camera.azimuth = 0.0  # mark the scene modified so every render really draws
        plotter.ren_win.Modified()
        t0 = time.perf_counter()
        plotter.render()
        plotter.screenshot(return_img=True)
        times.append(time.perf_counter() - t0)
    times.sort()
    print(json.dumps({"median_s": times[len(times) // 2], "pyvista": pv.__version__,
                      "vtk": vtk.vtkVersion.GetVTKVersion()}))
    plotter.close()


if __name__ == "__main__":
    main()
