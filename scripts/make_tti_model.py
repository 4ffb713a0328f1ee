#!/usr/bin/env python3
"""Writes the per-cell TTI model of inputs/tti_fold.toml: Thomsen parameters on
a 40 m grid (HDF5, dlm's model layout), a fold whose symmetry axis follows the
layering: tilt(x, z) = 40 sin(2 pi x / 480 m) degrees, fading with depth, and
vp0 growing with depth.

    scripts/make_tti_model.py [OUT.h5]   (default inputs/tti_fold_model.h5)
"""
import sys

import h5py
import numpy as np

out = sys.argv[1] if len(sys.argv) > 1 else "inputs/tti_fold_model.h5"
step = 40.0
n = (13, 13, 13)  # 0 .. 480 m per axis
x, y, z = np.meshgrid(*(np.arange(k) * step for k in n), indexing="ij")
vp0 = 2800.0 + 1.2 * z
fields = {
    "vp0": vp0,
    "vs0": vp0 / 1.8,
    "rho": 2300.0 + 0.2 * z,
    "epsilon": np.full(n, 0.20),
    "delta": np.full(n, 0.08),
    "gamma": np.full(n, 0.12),
    "tilt": 40.0 * np.sin(2 * np.pi * x / 480.0) * (1.0 - 0.5 * z / 480.0),
    "azimuth": np.zeros(n),
}
with h5py.File(out, "w") as f:
    for name, v in fields.items():
        # float32, compressed: the file is small enough to keep in inputs/.
        f.create_dataset(name, data=v.astype(np.float32), compression="gzip", shuffle=True)
    f.attrs["spacing"] = [step, step, step]
    f.attrs["origin"] = [0.0, 0.0, 0.0]
print(f"{out}: {n[0]} x {n[1]} x {n[2]} points at {step} m, tilt "
      f"{fields['tilt'].min():.1f} .. {fields['tilt'].max():.1f} degrees")
