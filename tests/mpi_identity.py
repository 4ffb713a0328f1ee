#!/usr/bin/env python3
"""`mpirun -np N dlm run SCENE`: receiver traces and snapshots bit-identical to
the single-process run, on 2, 3 and 4 ranks (oversubscribed), in float and
double, for scenes that between them take every medium representation,
absorbing layers (the sponge and the PML), a free surface, periodic axes,
point and moment sources and receivers whose weights straddle the boxes; a
checkpoint written on 2 ranks finishes on 3 and on 1 as one process does (the
PML's memory too); rank grids that do not fit are refused
with one message and exit 2 on every rank, without a hang.

    mpi_identity.py DLM [MPIRUN]
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

import h5py
import numpy as np

dlm = sys.argv[1]
mpirun = sys.argv[2] if len(sys.argv) > 2 else shutil.which("mpirun") or "mpirun"
failures = []
# Root in CI containers: Open MPI's own switches, here and nowhere else.
env = dict(os.environ, OMP_NUM_THREADS="1", OMP_PROC_BIND="false",
           OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1",
           # Kokkos' start-up warnings (oversubscribed cores) on other ranks
           # could break into the one error line the refusals are checked by.
           KOKKOS_DISABLE_WARNINGS="1")


def check(ok, what):
    if not ok:
        failures.append(what)
    return ok


sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from identity_scenes import SCENES, scene_file  # noqa: E402


def run(ranks, scene, *args, timeout=300):
    cmd = [dlm, "run", scene, *args]
    if ranks > 1:
        cmd = [mpirun, "-np", str(ranks), "--oversubscribe", "--bind-to", "none"] + cmd
    try:
        return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None


def datasets(path):
    """Every receiver and snapshot dataset: name -> array (raw dtype)."""
    out = {}
    with h5py.File(path, "r") as h:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset) and name.split("/")[0] in ("receivers",
                                                                         "snapshots"):
                out[name] = obj[()]
        h.visititems(visit)
    return out


def same(a, b, what):
    if not check(a.keys() == b.keys(), f"{what}: datasets differ: {sorted(a.keys() ^ b.keys())}"):
        return False
    def differ(x, y):
        if x.dtype != y.dtype or x.shape != y.shape:
            return True
        if x.dtype.kind == "O":  # names: strings, compared as such
            return list(x.ravel()) != list(y.ravel())
        return x.tobytes() != y.tobytes()
    bad = [k for k in a if differ(a[k], b[k])]
    for k in bad[:4]:
        x, y = a[k], b[k]
        diff = (float(np.max(np.abs(x.astype(float) - y.astype(float))))
                if x.shape == y.shape and x.dtype.kind == "f" else "shape/dtype")
        failures.append(f"{what}: {k} not bit-identical (max |diff| {diff})")
    return not bad


# (scene, precision, kernel family, rank counts): every scene in both
# precisions on the host row kernels, and the portable one-thread-per-site
# kernels (what a GPU runs) on two scenes.
RUNS = [(n, p, "host", (1, 2, 3, 4)) for n in SCENES for p in ("float", "double")]
RUNS += [("homogeneous", "float", "portable", (1, 4)), ("thrust_fold", "double", "portable", (1, 3)),
         ("pml", "float", "portable", (1, 4))]

with tempfile.TemporaryDirectory() as tmp:
    for name, precision, family, counts in RUNS:
        # The double homogeneous run takes the full representation.
        extra = "[lattice]\nprecision = \"%s\"\nkernel = \"%s\"\n" % (precision, family)
        if name == "homogeneous" and precision == "double":
            extra += "representation = \"full\"\n"
        if name == "pml" and family == "portable":  # the PML beside the spring gather
            extra += "representation = \"full\"\n"
        ref = None
        for ranks in counts:
            prefix = f"{name}_{precision}_{family}_{ranks}"
            p = run(ranks, scene_file(tmp, name, prefix, extra))
            what = f"{name} {precision} {family} on {ranks} rank(s)"
            if not check(p is not None, f"{what}: timed out"):
                continue
            if not check(p.returncode == 0,
                         f"{what}: rc={p.returncode}\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}"):
                continue
            check(not os.path.exists(os.path.join(tmp, prefix + ".h5.partial")),
                  f"{what}: .partial left")
            d = datasets(os.path.join(tmp, prefix + ".h5"))
            if ranks == 1:
                ref = d
                peak = float(np.max(np.abs(d["receivers/displacement"])))
                check(peak > 0, f"{what}: all-zero traces")
                print(f"{what}: {len(d)} datasets, peak |u| {peak:.3e}")
                continue
            if ref is not None and same(ref, d, what):
                line = [l for l in p.stdout.splitlines() if l.startswith("decomposed")]
                print(f"{what}: bit-identical ({line[0] if line else 'no decomposition line'})")
                if name == "pml":
                    check("absorbing layers: PML" in p.stdout, f"{what}: not the PML: {p.stdout}")

    # A checkpoint written on 2 ranks, finished on 3 and on 1: the
    # one-process result (the PML's memory too, keyed by the whole grid).
    for name, every in (("thrust_fold", 60), ("pml", 20)):
        pre, extra = f"ckpt_{name}", "[lattice]\nprecision = \"double\"\n"
        scene = scene_file(tmp, name, pre, extra)
        with open(scene) as f:
            text = f.read()
        text = text.replace("energy_every = 7", f"energy_every = 7\ncheckpoint_every = {every}")
        with open(scene, "w") as f:
            f.write(text)
        p = run(2, scene)
        if not check(p is not None and p.returncode == 0, f"{name}: checkpoint run on 2 ranks: "
                     f"{p and p.returncode}\n{p and p.stderr[-2000:]}"):
            continue
        ck = os.path.join(tmp, pre + ".checkpoint.h5")
        check(os.path.exists(ck), f"{name}: no checkpoint written on 2 ranks")
        os.rename(os.path.join(tmp, pre + ".h5"), os.path.join(tmp, pre + "_2ranks.h5"))
        ck2 = os.path.join(tmp, pre + "_2ranks.checkpoint.h5")  # the 3-rank run may write its own
        shutil.copyfile(ck, ck2)
        ref = datasets(os.path.join(tmp, f"{name}_double_host_1.h5"))
        p = run(3, scene, "--restart", ck)
        if check(p is not None and p.returncode == 0,
                 f"{name}: restart on 3 ranks: {p and p.returncode}\n{p and p.stderr[-2000:]}"):
            check(f"restart: from step {every}" in p.stdout, f"restart line: {p.stdout[-500:]}")
            if same(ref, datasets(os.path.join(tmp, pre + ".h5")),
                    f"{name}: 2-rank checkpoint on 3 ranks"):
                print(f"{name}: checkpoint of 2 ranks finished on 3: bit-identical to one process")
        # And on one process (the checkpoint's state and volumes were written by 2 ranks).
        p = run(1, scene, "--restart", ck2)
        if check(p is not None and p.returncode == 0,
                 f"{name}: restart on 1 rank: {p and p.returncode}\n{p and p.stderr[-2000:]}"):
            if same(ref, datasets(os.path.join(tmp, pre + ".h5")),
                    f"{name}: 2-rank checkpoint on 1 rank"):
                print(f"{name}: checkpoint of 2 ranks finished on 1: bit-identical to one process")

    # The thinnest boxes the PML's window allows (20 points in y over 4 ranks:
    # 6, 6, 4, 4; the exchange's 4 rows come from one neighbour): the PML,
    # bit-identical to one process.
    p = run(4, scene_file(tmp, "pml", "pml_thin4"), "--set", "parallel.ranks=[1,4,1]")
    if check(p is not None and p.returncode == 0,
             f"pml on 4-point boxes: {p and p.returncode}\n{p and p.stderr[-2000:]}"):
        check("absorbing layers: PML" in p.stdout, f"pml on 4-point boxes: not the PML: {p.stdout}")
        if same(datasets(os.path.join(tmp, "pml_float_host_1.h5")),
                datasets(os.path.join(tmp, "pml_thin4.h5")), "pml on 4-point boxes"):
            print("pml on 4-point boxes ([1, 4, 1]): bit-identical to one process")

    # Boxes too thin for it (20 points, 10 pairs, in y over 6 ranks: 4, 4, 4,
    # 4, 2, 2): every rank falls back to the sponge together and says why.
    p = run(6, scene_file(tmp, "pml", "pml_thin2"), "--set", "parallel.ranks=[1,6,1]")
    if check(p is not None and p.returncode == 0,
             f"pml on thin boxes: {p and p.returncode}\n{p and p.stderr[-2000:]}"):
        line = [l for l in p.stdout.splitlines() if l.startswith("absorbing layers")]
        if check(len(line) == 1 and "sponge" in line[0] and "at least 4 points" in line[0],
                 f"pml on thin boxes: {line}"):
            print(f"pml on thin boxes: {line[0]}")

    # Rank grids that do not fit: one message, exit 2 on every rank, no hang.
    base = os.path.join(tmp, "bad.toml")
    with open(base, "w") as f:
        f.write(f"""
[grid]
spacing = 10.0
points = [4, 4, 16]
[time]
duration = 0.01
[[medium]]
type = "isotropic"
vp = 3000.0
vs = 1700.0
rho = 2400.0
[[source]]
position = [15.0, 15.0, 75.0]
f0 = 40.0
[boundary]
thickness = 0
[output]
folder = "{tmp}"
prefix = "bad"
""")
    for ranks, sets, want in (
            (2, ["--set", "parallel.ranks=[3,1,1]"], "parallel.ranks"),
            (2, ["--set", "parallel.ranks=[1,1,2]"], "parallel.ranks"),
            (3, ["--set", "parallel.ranks=[3,1,1]"], "parallel.ranks"),
            (5, [], "parallel"),
            (3, ["--set", "grid.points=[2,2,16]", "--set", "source.0.position=[5.0,5.0,75.0]"],
             "parallel"),
            # Found by rank 0 alone, as it opens the output: still every rank's exit.
            (2, ["--set", "output.folder=\"/proc/dlm-cannot-create\""], "output.folder")):
        p = run(ranks, base, *sets, timeout=120)
        what = f"{ranks} ranks with {' '.join(sets[1::2]) or 'the chosen grid'}"
        if not check(p is not None, f"{what}: hung"):
            continue
        # Other ranks' start-up warnings may share a line with it.
        msgs = re.findall(r"dlm: error: [^\n]*", p.stderr)
        check(p.returncode == 2, f"{what}: rc={p.returncode}, stderr={p.stderr[-800:]!r}")
        check(len(msgs) == 1 and want in msgs[0] and "allowed" in msgs[0],
              f"{what}: messages {msgs!r}")
        check(not os.path.exists(os.path.join(tmp, "bad.h5.partial"))
              and not os.path.exists(os.path.join(tmp, "bad.h5")), f"{what}: output written")
        if msgs:
            print(f"{what}: rc {p.returncode}: {msgs[0]}")

for f in failures:
    print("FAIL:", f)
print("mpi_identity:", "FAILED" if failures else "all checks passed")
sys.exit(1 if failures else 0)
