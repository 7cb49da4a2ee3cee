"""Writes the spoked wheel of examples/rolling_wheel.toml as an OBJ (the path given, normally
examples/meshes/wheel.obj): a rim of 48 boxes and six spokes in the XY plane, its axle along z,
radius 1 to the rim's outer edge, 0.16 thick. With ``--textured``, each vertex also gets texture
coordinates projected along the axle, the front side (z > 0) on the left of the image and the
back side beside it (u = 0.45 (1 + x)/2, plus 0.5 behind; v = (1 − y)/2 in glTF's convention),
and every other face (the rim's and the spokes' edges) a small rectangle of its own in the strip
u > 0.96: relexport bakes each texel for one surface point, so no two faces may share texels.
As examples/meshes/wheel_textured.obj, for the painted wheel examples/meshes/wheel.png that
scripts/wheel_texture.py draws."""
import math
import sys

out = sys.argv[1]
textured = "--textured" in sys.argv[2:]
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
    if textured:
        # Per face corner: the two sides projected, each edge face its own rectangle.
        uv, refs = [], []
        edges = [q for q in faces if len({round(verts[i - 1][2], 6) for i in q}) > 1]
        for q in faces:
            zs = {round(verts[i - 1][2], 6) for i in q}
            corner = []
            if len(zs) == 1:
                shift = 0.0 if zs.pop() > 0 else 0.5
                for i in q:
                    x, y, _ = verts[i - 1]
                    uv.append((0.45 * (1 + x) / 2 + shift, (1 + y) / 2))
                    corner.append(len(uv))
            else:
                k = edges.index(q)
                v0, v1 = (k + 0.1) / len(edges), (k + 0.9) / len(edges)
                for a, b in [(0.965, v0), (0.995, v0), (0.995, v1), (0.965, v1)]:
                    uv.append((a, b))
                    corner.append(len(uv))
            refs.append(corner)
        for a, b in uv:
            f.write(f"vt {a:.6f} {b:.6f}\n")
        for q, corner in zip(faces, refs, strict=True):
            f.write("f " + " ".join(f"{i}/{c}" for i, c in zip(q, corner, strict=True)) + "\n")
    else:
        for q in faces:
            f.write("f " + " ".join(map(str, q)) + "\n")
