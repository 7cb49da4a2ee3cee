#!/usr/bin/env python3
"""The light-cone kernel written as vectorised numpy, the peer `relexport bench` measures against.

Same formulas as relexport's per-vertex kernel (src/frame.rs, src/lightcone): Lorentz-contracted
offsets given, closed-form retarded time in the cancellation-free form, apparent position,
Doppler factor in the stable form, the object's clock at emission, light travel time. Observer at
rest, one inertial object. Prints one JSON line: {"vertices": N, "median_s": ..., "vertices_per_s": ...}.

usage: peer_numpy.py VERTICES REPEATS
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


def main():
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
