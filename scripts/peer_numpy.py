#!/usr/bin/env python3
"""The light-cone kernel written as vectorised numpy, the peer `relexport bench` measures against.

Same formulas as relexport's per-vertex kernel (src/frame/kernel.rs, src/lightcone): Lorentz-contracted
offsets given, closed-form retarded time in the cancellation-free form, apparent position,
Doppler factor in the stable form, the object's clock at emission, light travel time. Observer at
rest, one inertial object. Prints one JSON line: {"vertices": N, "median_s": ..., "vertices_per_s": ...}.

usage: peer_numpy.py VERTICES REPEATS
       peer_numpy.py --export SEGMENTS FRAMES DIR

With --export it does the whole job of `relexport export` on a moving UV sphere of SEGMENTS
segments (welded like relexport's builtin: SEGMENTS*(SEGMENTS/2 - 1) + 2 vertices): builds the
mesh, solves every vertex for each of FRAMES frames and writes per frame the same attributes
relexport's .glb carries (f32 position, colour, HDR colour, (D, clock, light time), u32 indices)
as raw arrays into DIR/frame_NNNNN.bin. Prints {"vertices": N, "bytes_per_frame": B}.
"""
import json
import sys
import time

import numpy as np


def kernel(offsets, clock_offsets, base, beta, t_o):
    speed = np.linalg.norm(beta)
    one_minus = 1.0 - speed
    one_minus_b2 = one_minus * (1.0 + speed)
    gamma = 1.0 / np.sqrt(one_minus_b2)
    p = base + offsets
    p2 = np.einsum("ij,ij->i", p, p)
    b = p @ beta
    s = np.sqrt(b * b + one_minus_b2 * p2)
    with np.errstate(divide="ignore", invalid="ignore"):
        dt = np.where(b >= 0.0, -p2 / (b + s), (b - s) / one_minus_b2)
    dt = np.where(p2 == 0.0, 0.0, dt)
    d = p + np.outer(dt, beta)
    dist = np.sqrt(np.einsum("ij,ij->i", d, d))
    n = d / dist[:, None]
    bhat = beta / speed
    sv = bhat + n
    denom = one_minus + 0.5 * speed * np.einsum("ij,ij->i", sv, sv)
    doppler = 1.0 / (gamma * denom)
    clock = (t_o + dt) / gamma + clock_offsets
    return d, doppler, clock, dist


def sphere(segments):
    """A welded UV sphere of radius 3: rings of `segments` points between two poles."""
    rings = segments // 2
    theta = np.pi * np.arange(1, rings) / rings
    phi = 2.0 * np.pi * np.arange(segments) / segments
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack([st * np.cos(phi), np.broadcast_to(ct, (rings - 1, segments)),
                     -st * np.sin(phi)], axis=-1).reshape(-1, 3)
    points = 3.0 * np.vstack([[0.0, 1.0, 0.0], ring, [0.0, -1.0, 0.0]])
    idx = 1 + np.arange((rings - 1) * segments).reshape(rings - 1, segments)
    nxt = np.roll(idx, -1, axis=1)
    top = np.stack([np.zeros(segments, dtype=np.int64), idx[0], nxt[0]], axis=-1)
    bottom_pole = len(points) - 1
    bottom = np.stack([idx[-1], np.full(segments, bottom_pole), nxt[-1]], axis=-1)
    a, b, c, d = idx[:-1], idx[1:], nxt[1:], nxt[:-1]
    quads = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    return points, np.concatenate([top, quads, bottom]).astype(np.uint32)


def export(segments, frames, out):
    import os
    points, tris = sphere(segments)
    beta = np.array([0.9, 0.0, 0.1])
    speed = np.linalg.norm(beta)
    gamma = 1.0 / np.sqrt((1.0 - speed) * (1.0 + speed))
    bhat = beta / speed
    offsets = points - np.outer(points @ bhat, bhat) * (1.0 - 1.0 / gamma)
    clock_offsets = -(points @ beta)
    colour = np.full((len(points), 3), 0.8, dtype=np.float32)
    os.makedirs(out, exist_ok=True)
    size = 0
    for k in range(frames):
        t_o = 2.0 * k / (frames - 1)
        base = np.array([-2.0, 0.0, -20.0]) + beta * t_o
        d, doppler, clock, dist = kernel(offsets, clock_offsets, base, beta, t_o)
        rel = np.stack([doppler, clock, dist], axis=-1).astype(np.float32)
        with open(os.path.join(out, f"frame_{k:05d}.bin"), "wb") as f:
            for a in (d.astype(np.float32), colour, colour, rel, tris):
                a.tofile(f)
        size = os.path.getsize(os.path.join(out, f"frame_{k:05d}.bin"))
    print(json.dumps({"vertices": len(points), "triangles": len(tris), "bytes_per_frame": size,
                      "numpy": np.__version__}))


def main():
    if sys.argv[1] == "--export":
        export(int(sys.argv[2]), int(sys.argv[3]), sys.argv[4])
        return
    n = int(sys.argv[1])
    repeats = int(sys.argv[2])
    rng = np.random.default_rng(7)
    offsets = rng.uniform(-1.0, 1.0, size=(n, 3))
    beta = np.array([0.8, 0.0, 0.0])
    clock_offsets = -(offsets @ beta)
    base = np.array([-8.0, 0.0, -20.0])
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        kernel(offsets, clock_offsets, base, beta, 3.0)
        times.append(time.perf_counter() - t0)
    times.sort()
    median = times[len(times) // 2]
    print(json.dumps({"vertices": n, "median_s": median, "vertices_per_s": n / median,
                      "numpy": np.__version__}))


if __name__ == "__main__":
    main()
