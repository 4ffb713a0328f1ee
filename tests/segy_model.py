#!/usr/bin/env python3
"""`[model] format = "segy"`: vp, vs, rho volumes written by segyio here, and
the same model (the samples as segyio reads them back) in dlm's HDF5 layout.
Runs on the SEG-Y model, also with its axes permuted, must equal the HDF5
model's run bit for bit (the same medium at every site), as must a per-cell
TTI model (mode = "thomsen") and a C_ij model (mode = "cij"), and each kind
of bad SEG-Y input is refused with one message naming the file and the trace or
field."""
import os
import re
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


NIL, NXL, NS = 6, 5, 8
ILINES = [10 + 2 * i for i in range(NIL)]
XLINES = [100 + j for j in range(NXL)]
STEP = 20.0  # m, along every axis


def model():
    i, j, k = np.meshgrid(np.arange(NIL), np.arange(NXL), np.arange(NS), indexing="ij")
    rng = np.random.default_rng(7)
    vp = 2600.0 + 40.0 * i + 25.0 * j + 60.0 * k + rng.uniform(0, 30, i.shape)
    vs = vp / (1.75 + 0.02 * k)
    rho = 2000.0 + 0.1 * vp + rng.uniform(0, 10, i.shape)
    return {"vp": vp, "vs": vs, "rho": rho}


def write_segy(path, vol, fmt=5, coords=True, interval_us=int(STEP * 1000)):
    """vol: [inline][crossline][sample]."""
    nil, nxl, ns = vol.shape
    spec = segyio.spec()
    spec.sorting = segyio.TraceSortingFormat.INLINE_SORTING
    spec.format = fmt
    spec.samples = list(range(ns))
    spec.ilines = [10 + 2 * i for i in range(nil)]
    spec.xlines = [100 + j for j in range(nxl)]
    with segyio.create(path, spec) as f:
        tr = 0
        for a, il in enumerate(spec.ilines):
            for b, xl in enumerate(spec.xlines):
                h = {segyio.TraceField.INLINE_3D: il, segyio.TraceField.CROSSLINE_3D: xl,
                     segyio.TraceField.TRACE_SAMPLE_COUNT: ns,
                     segyio.TraceField.TRACE_SAMPLE_INTERVAL: interval_us}
                if coords:
                    # Centimetres with scalar -100; inline along x, crossline along y.
                    h[segyio.TraceField.SourceGroupScalar] = -100
                    h[segyio.TraceField.CDP_X] = int(round(500000 + a * STEP * 100))
                    h[segyio.TraceField.CDP_Y] = int(round(200000 + b * STEP * 100))
                f.header[tr] = h
                f.trace[tr] = np.asarray(vol[a, b], dtype=np.int32 if fmt == 2 else np.float32)
                tr += 1
        f.bin.update({segyio.BinField.SortingCode: segyio.TraceSortingFormat.INLINE_SORTING,
                      segyio.BinField.Samples: ns, segyio.BinField.Interval: interval_us,
                      segyio.BinField.Format: fmt})


def read_segy(path):
    """The samples as segyio reads them, [inline][crossline][sample]."""
    with segyio.open(path, "r", ignore_geometry=True) as f:
        out = np.zeros((NIL, NXL, NS))
        for t in range(f.tracecount):
            h = f.header[t]
            a = ILINES.index(h[segyio.TraceField.INLINE_3D])
            b = XLINES.index(h[segyio.TraceField.CROSSLINE_3D])
            out[a, b] = f.trace[t]
        return out


def scene_text(tmp, prefix, model_table, mode="isotropic"):
    return f"""
[grid]
spacing = 10.0
points = [12, 12, 12]
[time]
duration = 0.008
dt = 0.0004
[{model_table}
mode = "{mode}"
[[source]]
type = "force"
position = [55.0, 55.0, 55.0]
direction = [0.3, 0.2, 1.0]
amplitude = 1.0e9
wavelet = "ricker"
f0 = 60.0
t0 = 0.0
[boundary]
thickness = 0
[[receiver]]
position = [75.0, 45.0, 62.5]
[[receiver]]
position = [30.0, 65.0, 20.0]
[output]
folder = "{tmp}"
prefix = "{prefix}"
energy_every = 1000
"""


def run(tmp, prefix, model_table, mode="isotropic"):
    path = os.path.join(tmp, prefix + ".toml")
    with open(path, "w") as f:
        f.write(scene_text(tmp, prefix, model_table, mode))
    p = subprocess.run([dlm, "run", path], capture_output=True, text=True)
    return p


def media_line(log):
    m = re.search(r"vp (\d+)\.\.(\d+) m/s, Courant limit ([0-9.]+)", log)
    return m.groups() if m else None


with tempfile.TemporaryDirectory() as tmp:
    m = model()
    files = {}
    for q, fmt in (("vp", 5), ("vs", 5), ("rho", 1)):  # rho as IBM float
        files[q] = os.path.join(tmp, q + ".sgy")
        write_segy(files[q], m[q], fmt)
    stored = {q: read_segy(files[q]) for q in files}
    h5 = os.path.join(tmp, "model.h5")
    with h5py.File(h5, "w") as f:
        for q in stored:
            f[q] = stored[q]  # [x][y][z] = [inline][crossline][sample]
        f.attrs["spacing"] = [STEP, STEP, STEP]
        f.attrs["origin"] = [0.0, 0.0, 0.0]

    ref = run(tmp, "ref", f'model]\nfile = "{h5}"')
    check(ref.returncode == 0, f"HDF5 model run: rc={ref.returncode}\n{ref.stderr}")
    segy_table = ('model]\nformat = "segy"\n'
                  + "".join(f'{q} = "{files[q]}"\n' for q in ("vp", "vs", "rho")))
    got = run(tmp, "segy", segy_table)
    check(got.returncode == 0, f"SEG-Y model run: rc={got.returncode}\n{got.stderr}")

    # The same model with SEG-Y inline = z, crossline = y, sample = x.
    perm = {}
    for q in ("vp", "vs", "rho"):
        perm[q] = os.path.join(tmp, q + "_zyx.sgy")
        write_segy(perm[q], np.transpose(stored[q], (2, 1, 0)), 5)
    # Sample spacing from the header's interval; inline spacing given here.
    perm_table = ('model]\nformat = "segy"\naxes = ["sample", "crossline", "inline"]\n'
                  + "".join(f'{q} = "{perm[q]}"\n' for q in ("vp", "vs", "rho")))
    pgot = run(tmp, "perm", perm_table)
    check(pgot.returncode == 0, f"permuted SEG-Y model run: rc={pgot.returncode}\n{pgot.stderr}")

    if ref.returncode == 0 and got.returncode == 0 and pgot.returncode == 0:
        with h5py.File(os.path.join(tmp, "ref.h5"), "r") as f:
            uref = f["receivers/displacement"][:]
        peak = float(np.max(np.abs(uref)))
        check(peak > 0, "reference run: all-zero traces")
        for prefix, p in (("segy", got), ("perm", pgot)):
            with h5py.File(os.path.join(tmp, prefix + ".h5"), "r") as f:
                u = f["receivers/displacement"][:]
            diff = float(np.max(np.abs(u - uref)))
            check(diff == 0.0, f"{prefix}: max |u - u_hdf5| = {diff} of peak {peak}")
            check(media_line(p.stdout) == media_line(ref.stdout) and media_line(ref.stdout),
                  f"{prefix}: media {media_line(p.stdout)} vs HDF5 {media_line(ref.stdout)}")
            print(f"{prefix}: traces equal to the HDF5 model's (max diff {diff}, peak "
                  f"{peak:.3e}); media vp/Courant {media_line(p.stdout)}")

    # Per-cell TTI (mode = "thomsen") from SEG-Y: epsilon, delta, gamma and
    # the tilt may be zero or negative; against the same samples in HDF5.
    i, j, k = np.meshgrid(np.arange(NIL), np.arange(NXL), np.arange(NS), indexing="ij")
    tti = {"vp0": m["vp"], "vs0": m["vp"] / 1.9, "rho": m["rho"],
           "epsilon": 0.1 + 0.0 * k, "delta": -0.05 + 0.1 * (j % 2), "gamma": 0.05 + 0.0 * k,
           "tilt": -30.0 + 30.0 * (i % 3)}  # few media up to scale: a fast test
    tfiles = {}
    for q, vol in tti.items():
        tfiles[q] = os.path.join(tmp, "tti_" + q + ".sgy")
        write_segy(tfiles[q], vol, 5)
    tstored = {q: read_segy(tfiles[q]) for q in tfiles}
    th5 = os.path.join(tmp, "tti.h5")
    with h5py.File(th5, "w") as f:
        for q in tstored:
            f[q] = tstored[q]
        f.attrs["spacing"] = [STEP, STEP, STEP]
        f.attrs["origin"] = [0.0, 0.0, 0.0]
    tref = run(tmp, "tti_ref", f'model]\nfile = "{th5}"', mode="thomsen")
    tgot = run(tmp, "tti_segy", 'model]\nformat = "segy"\n'
               + "".join(f'{q} = "{tfiles[q]}"\n' for q in tfiles), mode="thomsen")
    check(tref.returncode == 0 and tgot.returncode == 0,
          f"thomsen runs: rc {tref.returncode}, {tgot.returncode}\n{tref.stderr}\n{tgot.stderr}")
    if tref.returncode == 0 and tgot.returncode == 0:
        with h5py.File(os.path.join(tmp, "tti_ref.h5"), "r") as f:
            uref = f["receivers/displacement"][:]
        with h5py.File(os.path.join(tmp, "tti_segy.h5"), "r") as f:
            u = f["receivers/displacement"][:]
        diff = float(np.max(np.abs(u - uref)))
        check(diff == 0.0 and np.max(np.abs(uref)) > 0, f"thomsen: max |u - u_hdf5| = {diff}")
        groups = re.search(r"(\d+) media up to scale", tgot.stdout)
        check(groups is not None, f"thomsen: no certification line in {tgot.stdout!r}")
        print(f"thomsen: SEG-Y run equal to the HDF5 run (max diff {diff}); "
              f"{groups.group(0) if groups else '?'}")

    # The 21 C_ij per cell (mode = "cij"): signed and zero entries, from SEG-Y
    # against the same samples in HDF5.
    lam = stored["rho"] * (stored["vp"] ** 2 - 2 * stored["vs"] ** 2)
    mu = stored["rho"] * stored["vs"] ** 2
    cij = {f"c{a}{b}": np.zeros_like(mu) for a in range(1, 7) for b in range(a, 7)}
    for a in range(1, 4):
        cij[f"c{a}{a}"] = lam + 2 * mu
        cij[f"c{a + 3}{a + 3}"] = mu
        for b in range(a + 1, 4):
            cij[f"c{a}{b}"] = lam
    cij["c15"] = -0.05 * mu  # a small signed coupling
    cij["rho"] = stored["rho"]
    cfiles = {}
    for q, vol in cij.items():
        cfiles[q] = os.path.join(tmp, "cij_" + q + ".sgy")
        write_segy(cfiles[q], vol, 5)
    cstored = {q: read_segy(cfiles[q]) for q in cfiles}
    ch5 = os.path.join(tmp, "cij.h5")
    with h5py.File(ch5, "w") as f:
        for q in cstored:
            f[q] = cstored[q]
        f.attrs["spacing"] = [STEP, STEP, STEP]
    cref = run(tmp, "cij_ref", f'model]\nfile = "{ch5}"', mode="cij")
    cgot = run(tmp, "cij_segy", 'model]\nformat = "segy"\n'
               + "".join(f'{q} = "{cfiles[q]}"\n' for q in cfiles), mode="cij")
    check(cref.returncode == 0 and cgot.returncode == 0,
          f"cij runs: rc {cref.returncode}, {cgot.returncode}\n{cref.stderr}\n{cgot.stderr}")
    if cref.returncode == 0 and cgot.returncode == 0:
        with h5py.File(os.path.join(tmp, "cij_ref.h5"), "r") as f:
            uref = f["receivers/displacement"][:]
        with h5py.File(os.path.join(tmp, "cij_segy.h5"), "r") as f:
            u = f["receivers/displacement"][:]
        diff = float(np.max(np.abs(u - uref)))
        check(diff == 0.0 and np.max(np.abs(uref)) > 0, f"cij: max |u - u_hdf5| = {diff}")
        groups = re.search(r"(\d+) media up to scale", cgot.stdout)
        print(f"cij: SEG-Y run equal to the HDF5 run (max diff {diff}); "
              f"{groups.group(0) if groups else '?'}")

    # Bad input: one message naming the file, the trace or field, the range.
    def refused(name, table, *needles):
        p = run(tmp, "bad_" + name, table)
        ok = p.returncode == 2 and all(n in p.stderr for n in needles)
        check(ok, f"{name}: rc={p.returncode}, stderr={p.stderr!r}, want {needles}")
        check(not os.path.exists(os.path.join(tmp, "bad_" + name + ".h5.partial")),
              f"{name}: a partial output was written")
        if ok:
            print(f"{name}: refused: {p.stderr.strip().splitlines()[-1]}")

    def with_vp(path):
        return ('model]\nformat = "segy"\n' + f'vp = "{path}"\nvs = "{files["vs"]}"\n'
                + f'rho = "{files["rho"]}"\n')

    text = os.path.join(tmp, "notes.sgy")
    with open(text, "w") as f:
        f.write("this is a velocity model, honestly\n" * 200)
    refused("not_segy", with_vp(text), "model.vp", text, "not SEG-Y")

    irregular = os.path.join(tmp, "irregular.sgy")
    write_segy(irregular, m["vp"])
    with segyio.open(irregular, "r+", ignore_geometry=True) as f:
        f.header[7] = {segyio.TraceField.INLINE_3D: ILINES[0],
                       segyio.TraceField.CROSSLINE_3D: XLINES[0]}
    refused("irregular", with_vp(irregular), "model.vp", irregular, "irregular geometry",
            "trace 7")

    ints = os.path.join(tmp, "int32.sgy")
    write_segy(ints, np.round(m["vp"]), fmt=2)
    refused("format", with_vp(ints), "model.vp", ints, "sample format 2", "allowed: format 1")

    for name, bad in (("nan", np.nan), ("negative", -1500.0)):
        vol = m["vp"].copy()
        vol[2, 3, 4] = bad
        path = os.path.join(tmp, name + ".sgy")
        write_segy(path, vol)
        trace = 2 * NXL + 3
        refused(name, with_vp(path), "model.vp", path, f"trace {trace} ", "inline 14",
                "crossline 103", "sample 4", "finite and > 0")

    silent = os.path.join(tmp, "silent.sgy")
    write_segy(silent, m["vp"], coords=False)
    refused("silent", with_vp(silent), "model.vp", silent, "model.spacing[0]")

    other = os.path.join(tmp, "other.sgy")
    write_segy(other, m["vp"][:, :4, :])
    refused("geometry", with_vp(other), "model.vs", "model.vp", "allowed: the geometry")

    refused("axes", segy_table + 'axes = ["inline", "inline", "sample"]\n', "model.axes",
            "permutation")

for f in failures:
    print("FAIL:", f)
print("segy_model:", "FAILED" if failures else "all checks passed")
sys.exit(1 if failures else 0)
