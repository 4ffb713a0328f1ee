#!/usr/bin/env python3
"""A refactor changes no number: run a fixed set of scenes with one dlm binary,
then compare every dataset of their outputs bit for bit with another binary's.

    refactor_identity.py run DLM OUTDIR      # writes OUTDIR/<case>.h5 and .log
    refactor_identity.py compare DIR_A DIR_B # exit 1 on any difference

The cases: the MPI identity scenes (tests/identity_scenes.py) in float and
double, on the host row kernels and the portable ones, on 1 and 2 ranks, a
checkpoint and its restart, and the scenes in inputs/ cut to a few steps.
Runs are on one thread (OMP_NUM_THREADS=1), so that the energy sums'
order is fixed. The logs' lines without timings are compared too, and their
differences printed, but only the datasets decide.
"""
import os
import re
import shutil
import subprocess
import sys

try:
    import h5py
except ImportError:  # Debian's python3 has it (python3-h5py); another python3 may not
    if sys.executable != "/usr/bin/python3" and os.path.exists("/usr/bin/python3"):
        os.execv("/usr/bin/python3", ["/usr/bin/python3"] + sys.argv)
    raise

here = os.path.dirname(os.path.abspath(__file__))
root = os.path.dirname(here)
sys.path.insert(0, os.path.join(root, "tests"))
from identity_scenes import SCENES, scene_file  # noqa: E402

ENV = dict(os.environ, OMP_NUM_THREADS="1", OMP_PROC_BIND="false", KOKKOS_DISABLE_WARNINGS="1",
           OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1")

# The inputs/ scenes, cut short: (file, --set overrides).
CANONICAL = {
    "homogeneous_iso": ("homogeneous_iso.toml", []),
    "layered_vti": ("layered_vti.toml", []),
    "pml_box": ("pml_box.toml", ["time.duration=0.03"]),
    "tti_fold": ("tti_fold.toml", ["time.duration=0.02", "snapshots.times=[0.01]"]),
    "paper_example": ("paper_example.toml", ["time.duration=0.01", "snapshots.times=[0.005]"]),
}


def run_cases(dlm, out):
    os.makedirs(out, exist_ok=True)
    mpirun = shutil.which("mpirun")
    cases = []  # (case, ranks, scene path, extra args)
    for name in SCENES:
        for precision in ("float", "double"):
            extra = f'[lattice]\nprecision = "{precision}"\n'
            case = f"{name}_{precision}"
            cases.append((case, 1, scene_file(out, name, case, extra), []))
    for name, precision in (("homogeneous", "float"), ("thrust_fold", "double"), ("pml", "float")):
        extra = f'[lattice]\nprecision = "{precision}"\nkernel = "portable"\n'
        if name == "pml":
            extra += 'representation = "full"\n'
        case = f"{name}_{precision}_portable"
        cases.append((case, 1, scene_file(out, name, case, extra), []))
    if mpirun:
        for name, precision in (("homogeneous", "float"), ("pml", "double")):
            case = f"{name}_{precision}_2ranks"
            extra = f'[lattice]\nprecision = "{precision}"\n'
            cases.append((case, 2, scene_file(out, name, case, extra), []))
    # A checkpoint every 20 steps, then a restart from the last one.
    ck = scene_file(out, "pml", "ckpt", '[lattice]\nprecision = "double"\n')
    with open(ck) as f:
        text = f.read()
    with open(ck, "w") as f:
        f.write(text.replace("energy_every = 7", "energy_every = 7\ncheckpoint_every = 20"))
    cases.append(("ckpt", 1, ck, []))
    cases.append(("ckpt_restart", 1, ck, ["--restart", os.path.join(out, "ckpt.checkpoint.h5"),
                                          "--set", 'output.prefix="ckpt_restart"']))
    for case, (toml, sets) in CANONICAL.items():
        args = []
        for s in sets + [f'output.folder="{out}"', f'output.prefix="{case}"']:
            args += ["--set", s]
        cases.append((case, 1, os.path.join(root, "inputs", toml), args))
    failed = 0
    for case, ranks, scene, args in cases:
        cmd = [dlm, "run", scene, *args]
        if ranks > 1:
            cmd = [mpirun, "-np", str(ranks), "--oversubscribe", "--bind-to", "none"] + cmd
        p = subprocess.run(cmd, capture_output=True, text=True, env=ENV)
        with open(os.path.join(out, case + ".log"), "w") as f:
            f.write(p.stdout)
            f.write(p.stderr)
        print(f"{case}: rc {p.returncode}", flush=True)
        failed += p.returncode != 0
    return 1 if failed else 0


def datasets(path):
    out = {}
    with h5py.File(path, "r") as h:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
        h.visititems(visit)
    return out


TIMING = re.compile(r"elapsed|ETA|updates/s|wall|took|halo exchange|free|MiB/s|\d s\b|ms\b|"
                    r"seconds|timed|per second|, \d+(\.\d+)? s")


def log_lines(path):
    folder = os.path.dirname(path)
    with open(path) as f:
        return [line.rstrip().replace(folder, "OUT") for line in f if not TIMING.search(line)]


def compare(a, b):
    bad = 0
    names = sorted(f for f in os.listdir(a) if f.endswith(".h5") and "checkpoint" not in f)
    for f in names:
        pa, pb = os.path.join(a, f), os.path.join(b, f)
        if not os.path.exists(pb):
            print(f"{f}: missing in {b}")
            bad += 1
            continue
        da, db = datasets(pa), datasets(pb)
        if da.keys() != db.keys():
            print(f"{f}: datasets differ: {sorted(da.keys() ^ db.keys())}")
            bad += 1
        diff = [k for k in da.keys() & db.keys()
                if da[k].dtype != db[k].dtype or da[k].shape != db[k].shape
                or (da[k].dtype.kind == "O" and list(da[k].ravel()) != list(db[k].ravel()))
                or (da[k].dtype.kind != "O" and da[k].tobytes() != db[k].tobytes())]
        for k in sorted(diff)[:5]:
            print(f"{f}: {k} not bit-identical")
        bad += bool(diff)
        print(f"{f}: {len(da)} datasets, {'identical' if not diff else f'{len(diff)} differ'}")
        la, lb = log_lines(pa[:-3] + ".log"), log_lines(pb[:-3] + ".log")
        if la != lb:
            only = [x for x in la if x not in lb][:3] + ["  ->"] + [x for x in lb if x not in la][:3]
            print(f"  log lines differ (review): " + "\n    ".join(only))
    print("refactor_identity:", f"{bad} of {len(names)} outputs differ" if bad
          else f"all {len(names)} outputs bit-identical")
    return 1 if bad or not names else 0


if __name__ == "__main__":
    if len(sys.argv) != 4 or sys.argv[1] not in ("run", "compare"):
        sys.exit(__doc__)
    sys.exit(run_cases(sys.argv[2], sys.argv[3]) if sys.argv[1] == "run"
             else compare(sys.argv[2], sys.argv[3]))
