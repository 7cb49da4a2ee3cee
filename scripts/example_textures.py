"""Writes the example textures into the folder given (examples/meshes): a 6 x 6 chessboard and a
stylised globe (equirectangular, the layout of builtin:sphere's texture coordinates)."""
import math
import struct
import sys
import zlib


def png(path, w, h, rows):
    raw = b"".join(b"\x00" + bytes(r) for r in rows)
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))

def srgb(x):
    x = min(max(x, 0.0), 1.0)
    v = 12.92 * x if x <= 0.0031308 else 1.055 * x ** (1 / 2.4) - 0.055
    return round(v * 255)

out = sys.argv[1]
# Chessboard: 6 x 6 squares of linear albedo 0.85 and 0.15 (Betts' plate 6), light at the top left.
n, px = 6, 32
rows = []
for y in range(n * px):
    row = []
    for x in range(n * px):
        a = 0.85 if (x // px + y // px) % 2 == 0 else 0.15
        row += [srgb(a)] * 3
    rows.append(row)
png(f"{out}/chessboard.png", n * px, n * px, rows)

# Globe: ocean, land from a smooth function of the direction, ice caps, a 30 degree graticule.
w, h = 512, 256
def land(p):
    x, y, z = p
    s = (math.sin(3.1 * x + 1.3) * math.cos(2.3 * y - 0.4) + math.sin(2.7 * z + 0.7 * x)
         + 0.6 * math.sin(5.3 * y + 2.1 * z) + 0.4 * math.cos(6.1 * x - 3.7 * z))
    return s
rows = []
for j in range(h):
    theta = math.pi * (j + 0.5) / h
    lat = 90 - math.degrees(theta)
    row = []
    for i in range(w):
        phi = 2 * math.pi * (i + 0.5) / w
        p = (math.sin(theta) * math.cos(phi), math.cos(theta), -math.sin(theta) * math.sin(phi))
        if abs(lat) > 72:
            c = (0.85, 0.88, 0.9)
        elif land(p) > 0.25:
            c = (0.45, 0.38, 0.2) if abs(lat) < 28 else (0.12, 0.32, 0.08)
        else:
            c = (0.03, 0.1, 0.35)
        lon = math.degrees(phi)
        if min(lat % 30, 30 - lat % 30) < 0.5 or min(lon % 30, 30 - lon % 30) < 0.6:
            c = (0.7, 0.7, 0.7)
        row += [srgb(v) for v in c]
    rows.append(row)
png(f"{out}/globe.png", w, h, rows)
