#!/usr/bin/env python3
"""`output.segy = true`: the shot gathers read back with segyio, against the
same run's HDF5 receivers read with h5py, and the refusal of a recording step
SEG-Y cannot hold."""
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np
import segyio

dlm = sys.argv[1]
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)


with tempfile.TemporaryDirectory() as tmp:
    scene = os.path.join(tmp, "gather.toml")
    with open(scene, "w") as f:
        f.write(f"""
[grid]
spacing = 10.0
points = [16, 16, 16]
[time]
duration = 0.02
dt = 0.0005
[[medium]]
type = "isotropic"
vp = 3000.0
vs = 1700.0
rho = 2400.0
[[source]]
type = "force"
position = [72.5, 75.0, 70.25]
direction = [0.0, 0.0, 1.0]
amplitude = 1.0e9
wavelet = "ricker"
f0 = 40.0
t0 = 0.0
[boundary]
thickness = 0
[[receiver]]
name = "odd"
position = [100.125, 60.5, 12.375]
[[receiver_line]]
name = "line"
from = [20.0, 75.0, 40.0]
to = [130.0, 75.0, 40.0]
count = 4
[output]
folder = "{tmp}"
prefix = "g"
receiver_every = 2
segy = true
""")
    p = subprocess.run([dlm, "run", scene], capture_output=True, text=True)
    check(p.returncode == 0, f"dlm run: rc={p.returncode}\n{p.stdout}\n{p.stderr}")
    if p.returncode == 0:
        with h5py.File(os.path.join(tmp, "g.h5"), "r") as h:
            names = [n.decode() if isinstance(n, bytes) else n for n in h["receivers/names"][:]]
            pos = h["receivers/positions"][:]
            t = h["receivers/time"][:]
            disp = h["receivers/displacement"][:]
            vel = h["receivers/velocity"][:]
            dt_s = h.attrs["dt_s"]
        nr, nt = len(names), len(t)
        check(nr == 5, f"{nr} receivers in the HDF5 file, expected 5")
        check(not os.path.exists(os.path.join(tmp, "g.sgy.partial")), "g.sgy.partial left")
        for fname, want in (("g.sgy", disp), ("g_velocity.sgy", vel)):
            path = os.path.join(tmp, fname)
            check(os.path.exists(path), f"{fname} not written")
            if not os.path.exists(path):
                continue
            with segyio.open(path, "r", ignore_geometry=True) as s:
                check(s.tracecount == 3 * nr, f"{fname}: {s.tracecount} traces, want {3 * nr}")
                check(len(s.samples) == nt, f"{fname}: {len(s.samples)} samples, want {nt}")
                step_us = round(2 * dt_s * 1e6)
                check(s.bin[segyio.BinField.Interval] == step_us,
                      f"{fname}: binary interval {s.bin[segyio.BinField.Interval]}, want {step_us}")
                check(s.bin[segyio.BinField.Format] == 5, f"{fname}: format not IEEE float")
                check(abs(segyio.tools.dt(s) - step_us) < 1e-9, f"{fname}: segyio dt")
                worst = 0.0
                for r in range(nr):
                    for c in range(3):
                        tr = 3 * r + c
                        hd = s.header[tr]
                        sc = hd[segyio.TraceField.SourceGroupScalar]
                        scale = 1.0 / -sc if sc < 0 else float(sc or 1)
                        ez = hd[segyio.TraceField.ElevationScalar]
                        escale = 1.0 / -ez if ez < 0 else float(ez or 1)
                        gx = hd[segyio.TraceField.GroupX] * scale
                        gy = hd[segyio.TraceField.GroupY] * scale
                        sx = hd[segyio.TraceField.SourceX] * scale
                        sy = hd[segyio.TraceField.SourceY] * scale
                        gz = -hd[segyio.TraceField.ReceiverGroupElevation] * escale
                        sz = hd[segyio.TraceField.SourceDepth] * escale
                        check(abs(gx - pos[r, 0]) < 1e-3 and abs(gy - pos[r, 1]) < 1e-3
                              and abs(gz - pos[r, 2]) < 1e-3,
                              f"{fname} trace {tr}: group ({gx}, {gy}, {gz}), want {pos[r]}")
                        check(abs(sx - 72.5) < 1e-3 and abs(sy - 75.0) < 1e-3
                              and abs(sz - 70.25) < 1e-3,
                              f"{fname} trace {tr}: source ({sx}, {sy}, {sz})")
                        check(hd[segyio.TraceField.TRACE_SAMPLE_INTERVAL] == step_us,
                              f"{fname} trace {tr}: sample interval")
                        check(hd[segyio.TraceField.TRACE_SAMPLE_COUNT] == nt,
                              f"{fname} trace {tr}: sample count")
                        check(hd[segyio.TraceField.TRACE_SEQUENCE_FILE] == tr + 1,
                              f"{fname} trace {tr}: sequence number")
                        check(hd[segyio.TraceField.TraceIdentificationCode] == (14, 13, 12)[c],
                              f"{fname} trace {tr}: component code")
                        # The float32 traces equal the HDF5 ones (float32 too in a float run).
                        worst = max(worst, float(np.max(np.abs(s.trace[tr] - want[r, c]))))
                peak = float(np.max(np.abs(want)))
                check(peak > 0, f"{fname}: all-zero traces")
                check(worst == 0.0, f"{fname}: max |segy - hdf5| = {worst} (peak {peak})")
                print(f"{fname}: {s.tracecount} traces x {nt} samples of {step_us} us, "
                      f"max |segy - hdf5| = {worst}, peak {peak:.3e}")
    # A recording step above SEG-Y's 65535 us is refused before the run.
    p = subprocess.run([dlm, "run", scene, "--set", "output.receiver_every=200", "--set",
                        "time.duration=0.2", "--set", f"output.prefix=\"long\""],
                       capture_output=True, text=True)
    check(p.returncode == 2 and "output.segy" in p.stderr and "65535" in p.stderr,
          f"long step: rc={p.returncode}, stderr={p.stderr!r}")
    check(not os.path.exists(os.path.join(tmp, "long.h5.partial")), "long: a partial file left")

for f in failures:
    print("FAIL:", f)
print("segy_output:", "FAILED" if failures else "all checks passed")
sys.exit(1 if failures else 0)
