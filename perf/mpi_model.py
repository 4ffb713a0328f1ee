#!/usr/bin/env python3
"""The scaling model on paper for issue #17: the SEG/EAGE overthrust model at
a = 5 m (20 x 20 x 4.65 km) on 8, 64 and 512 GPUs with dlm's pencil
decomposition: particles, device memory, halo bytes per step and the network
bandwidth a rank needs so that its halo exchange takes no longer than its
step (the exchange could then hide behind the interior).

    perf/mpi_model.py [--rate UPDATES_PER_S] [--bytes BYTES_PER_PARTICLE]

Assumptions, stated in the output: the scaled representation in float
(52 device bytes per particle, include/dlm/lattice/site_medium.hpp), one
exchange of u (3 components) per step, two halo rows per face, the rank grid
dlm chooses (fewest halo points), and a per-GPU update rate (default: 44
bytes per update -- u, u_prev, u_next, scale, 1/m -- at half of an H100's
3.35 TB/s, i.e. a kernel at 50 % of its memory roofline).
"""
import argparse

ap = argparse.ArgumentParser()
ap.add_argument("--rate", type=float, default=0.5 * 3.35e12 / 44)
ap.add_argument("--bytes", type=float, default=52.0)
args = ap.parse_args()

a = 5.0
nx, ny, nz = 4000, 4000, 930  # cubic index points (20 km, 20 km, 4.65 km)
nzh = nz // 2 + 2             # slots per column, halo included
scalar = 4                    # float


def dims_for(n):
    best = None
    for px in range(1, n + 1):
        if n % px:
            continue
        py = n // px
        faces = (px - 1) * ny * nz + (py - 1) * nx * nz
        if best is None or faces <= best[0]:
            best = (faces, px, py)
    return best[1], best[2]


print(f"overthrust at a = {a} m: {nx} x {ny} x {nz} points, {nx * ny * nz / 2:.3e} particles, "
      f"{nx * ny * nz / 2 * args.bytes / 1e9:.0f} GB in float (scaled)")
print(f"assumed update rate per GPU: {args.rate:.3e} particle updates/s")
print("| GPUs | rank grid | box (points) | particles per GPU | device memory per GPU | "
      "halo sent per step (interior box) | step time | bandwidth to hide the halo |")
print("|---|---|---|---|---|---|---|---|")
for n in (8, 64, 512):
    px, py = dims_for(n)
    bx, by = nx // px, ny // py
    sites = bx * by * nz / 2
    mem = (bx + 4) * (by + 4) * nzh * args.bytes  # padded slots
    nbx = min(2, px - 1)  # x neighbours of a box in the middle
    nby = min(2, py - 1)
    halo = (nbx * 2 * (by + 4) + nby * 2 * bx) * nzh * 3 * scalar
    step = sites / args.rate
    print(f"| {n} | {px} x {py} | {bx} x {by} x {nz} | {sites:.3e} | {mem / 1e9:.2f} GB | "
          f"{halo / 1e6:.1f} MB | {step * 1e3:.2f} ms | {halo / step / 1e9:.1f} GB/s |")
