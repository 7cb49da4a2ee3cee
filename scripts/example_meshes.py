"""Writes the spoked wheel of examples/rolling_wheel.toml as an OBJ (the path given, normally
examples/meshes/wheel.obj): a rim of 48 boxes and six spokes in the XY plane, its axle along z,
radius 1 to the rim's outer edge, 0.16 thick."""
import math
import sys

out = sys.argv[1]
verts, faces = [], []


def box(corners):
    """corners: 8 points, bottom 4 counter-clockwise then top 4."""
    base = len(verts)
    verts.extend(corners)
    quads = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    for q in quads:
        faces.append([base + i + 1 for i in q])


n, r_in, r_out, half = 48, 0.86, 1.0, 0.08
for k in range(n):
    a0, a1 = 2 * math.pi * k / n, 2 * math.pi * (k + 1) / n
    pts = []
    for z in (-half, half):
        pts += [(r_in * math.cos(a0), r_in * math.sin(a0), z), (r_out * math.cos(a0), r_out * math.sin(a0), z),
                (r_out * math.cos(a1), r_out * math.sin(a1), z), (r_in * math.cos(a1), r_in * math.sin(a1), z)]
    box(pts)
w = 0.05
for k in range(6):
    a = 2 * math.pi * k / 6
    c, s = math.cos(a), math.sin(a)
    def p(t, u, z, c=c, s=s):
        return (t * c - u * s, t * s + u * c, z)
    pts = []
    for z in (-half * 0.6, half * 0.6):
        pts += [p(0.08, -w, z), p(r_in, -w, z), p(r_in, w, z), p(0.08, w, z)]
    box(pts)
with open(out, "w") as f:
    f.write("# A spoked wheel (scripts/example_meshes.py): rim and six spokes, axle along z\n")
    for v in verts:
        f.write("v {:.6f} {:.6f} {:.6f}\n".format(*v))
    for q in faces:
        f.write("f " + " ".join(map(str, q)) + "\n")
