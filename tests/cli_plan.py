#!/usr/bin/env python3
"""`dlm plan --json` keys and consistency, accuracy.warn (stderr and the HDF5
root attribute), accuracy.require (exit 2, the spacing that meets it), bad
accuracy values, the 400 Hz Ricker of issue 16, grid.spacing = "auto", and the
time step (planned without time.dt_fraction, the fraction given, the assembled
operator's limit): dlm plan and dlm run choose the same and say why."""
import json
import math
import os
import subprocess
import sys
import tempfile

dlm, scene = sys.argv[1], sys.argv[2]
failures = []


def plan(*sets, path=scene):
    args = [dlm, "plan", path, "--json"]
    for s in sets:
        args += ["--set", s]
    p = subprocess.run(args, capture_output=True, text=True)
    d = json.loads(p.stdout) if p.returncode == 0 and p.stdout.strip() else None
    return p.returncode, d, p.stderr


def dispersion(d):
    """The worst receiver's dispersion term (the part the spacing controls)."""
    return max(r["dispersion_misfit"] for r in d["receivers"])


def check(cond, what):
    if not cond:
        failures.append(what)


rc, d, err = plan()
check(rc == 0 and d is not None, f"plan: rc={rc} {err}")
if d:
    for k in ("receivers", "predicted_misfit", "recommended_spacing_m", "media", "sources",
              "tradeoff", "cost", "dt_s", "spacing_m"):
        check(k in d, f"plan: key {k} missing")
    names = [r["name"] for r in d["receivers"]]
    check(names == ["near", "mid", "above"], f"plan: receivers {names}")
    for r in d["receivers"]:
        check({"name", "distance_m", "points_per_wavelength", "predicted_misfit"} <= set(r),
              f"plan: receiver keys {sorted(r)}")
    # distances from the scene file: source (50,50,50), receivers 10, 20, 20 m away
    check([round(r["distance_m"], 6) for r in d["receivers"]] == [10, 20, 20], "plan: distances")
    check(d["predicted_misfit"] == max(r["predicted_misfit"] for r in d["receivers"]),
          "plan: predicted_misfit is not the worst receiver's")
    check(d["target"] == 0.05, "plan: default target 0.05")
    check(4 <= len(d["tradeoff"]) <= 6, "plan: 4-6 trade-off rows")
    check(d["sources"][0]["dt_samples"] is True, "plan: 20 Hz at dt_max/2 is sampled")
    # f_max of the 20 Hz Ricker at 1 % of its peak: 2.77 f0
    check(abs(d["sources"][0]["f_max_hz"] / 20 - 2.77) < 0.01, "plan: Ricker band edge")
    check(abs(d["media"][0]["slowest_velocity_m_s"] - 1730) < 1e-6, "plan: slowest is vs")
    a = d["recommended_spacing_m"]
    check(a > 0, "plan: recommended spacing")
    # The recommendation's dispersion meets the target; 5 % coarser does not (grid.extent
    # is kept; thinner absorbing layers fit the coarser grid: their echo is apart).
    _, d1, _ = plan(f"grid.spacing={a}", "boundary.thickness=2")
    _, d2, _ = plan(f"grid.spacing={1.05 * a}", "boundary.thickness=2")
    check(d1 and dispersion(d1) <= 0.05, f"plan at {a} m: {d1 and dispersion(d1)}")
    check(d2 and dispersion(d2) > 0.05, f"plan at 1.05 x {a} m")
    # Each receiver's prediction: its dispersion and its boundaries' echo, combined.
    for r in d["receivers"]:
        e = r["echo"]
        check({"misfit", "face", "via_free_surface", "wave", "angle_deg", "share"} <= set(e),
              f"plan: echo keys {sorted(e)}")
        check(abs(r["predicted_misfit"] - math.hypot(r["dispersion_misfit"], e["misfit"]))
              <= 1e-5 * r["predicted_misfit"], f"plan: {r['name']} is not the two combined")
    # The receiver 20 m above the source (z force) meets the P wave's echo off the z- layer
    # (5 sites, 25 m) head on: its predicted echo against the one measured, this run's traces
    # against the same run's in a box four times as large, whose faces echo after the end.
    above = d["receivers"][2]
    check(above["echo"]["face"] == "z-" and above["echo"]["wave"] == "qP",
          f"plan: the echo above the source {above['echo']}")
    with tempfile.TemporaryDirectory() as tmp:
        runs = {}
        for name, sets in (("small", []), ("large", [
                "grid.extent=[400.0,400.0,400.0]", "source.0.position=[200.0,200.0,200.0]",
                "receiver.0.position=[210.0,200.0,200.0]",
                "receiver.1.position=[220.0,200.0,200.0]",
                "receiver.2.position=[200.0,200.0,180.0]"])):
            args = [dlm, "run", scene, "--set", "snapshots.times=[]", "--set",
                    f"output.folder={tmp}", "--set", f'output.prefix="{name}"']
            for x in sets:
                args += ["--set", x]
            p = subprocess.run(args, capture_output=True, text=True)
            check(p.returncode == 0, f"echo run {name}: rc={p.returncode} {p.stderr[-500:]}")
            runs[name] = os.path.join(tmp, name + ".h5")
        try:
            import h5py
            import numpy as np
            with h5py.File(runs["small"], "r") as fs, h5py.File(runs["large"], "r") as fl:
                u, ref = fs["receivers/displacement"][2], fl["receivers/displacement"][2]
            measured = float(np.sqrt(((u - ref) ** 2).sum() / (ref ** 2).sum()))
            ratio = above["echo"]["misfit"] / measured
            print(f"echo above the source: predicted {above['echo']['misfit']:.4f}, "
                  f"measured {measured:.4f} ({ratio:.2f}x)")
            check(1 / 1.5 <= ratio <= 1.5, f"echo above the source: predicted/measured {ratio}")
        except ImportError:
            print("note: no h5py, the measured echo not checked")

# Issue 16: a 400 Hz Ricker on a 5 m lattice with vs = 1730 m/s.
rc, d, err = plan("source.0.f0=400")
check(rc == 0 and d and d["sources"][0]["dt_samples"] is False, f"400 Hz: dt samples it? {err}")
check(d and d["media"][0]["points_per_wavelength"] < 1, "400 Hz: under one point per wavelength")

# grid.spacing = "auto" meets accuracy.target.
rc, d, err = plan('grid.spacing="auto"', "accuracy.target=0.1", "boundary.thickness=2")
check(rc == 0 and d and d["spacing_auto"] is True, f"auto: rc={rc} {err}")
if d:
    check(dispersion(d) <= 0.1, f"auto: dispersion misfit {dispersion(d)}")
    check(abs(d["spacing_m"] / d["recommended_spacing_m"] - 1) < 0.02, "auto: spacing")

# The time step. The scene gives time.dt_fraction = 0.5: an override.
rc, d, err = plan()
if d:
    t = d["time_step"]
    check(t["rule"] == "time.dt_fraction" and t["fraction_of_limit"] == 0.5
          and t["limit"] == "certified dt_max" and t["margin"] == 0.9,
          f"time step, fraction given: {t}")
    check(abs(d["dt_s"] / (0.5 * t["dt_max_s"]) - 1) < 1e-5, f"dt_s {d['dt_s']} != 0.5 dt_max")
    check("time.dt_fraction given" in t["why"], f"time step: why {t['why']!r}")
with tempfile.TemporaryDirectory() as tmp:
    # Without it: planned. Receivers 10-20 m away meet the default target at the margin
    # (in a periodic box: no layer's echo).
    planned = os.path.join(tmp, "planned.toml")
    with open(scene) as f:
        text = f.read()
    check("dt_fraction = 0.5" in text, "the example scene gives dt_fraction = 0.5")
    with open(planned, "w") as f:
        f.write(text.replace("dt_fraction = 0.5", "").replace(
            "[grid]\n", "[grid]\nperiodic = [true, true, true]\n").replace(
            "thickness = 5 ", "thickness = 0 "))
    rc, d, err = plan(path=planned)
    check(rc == 0 and d, f"planned: rc={rc} {err}")
    if d:
        t = d["time_step"]
        check(t["rule"] == "planned" and t["fraction_of_limit"] == 0.9
              and t["predicted_misfit"] <= 0.05 and t["predicted_misfit"] == d["predicted_misfit"],
              f"planned time step: {t}")
        check(abs(d["dt_s"] / (0.9 * t["dt_max_s"]) - 1) < 1e-5, f"dt_s {d['dt_s']} != 0.9 dt_max")
        r = subprocess.run([dlm, "run", planned, "--set", "time.duration=0.004", "--set",
                            "snapshots.times=[]", "--set", f"output.folder={tmp}"],
                           capture_output=True, text=True)
        line = [l for l in r.stdout.splitlines() if l.startswith("time step: ")]
        check(r.returncode == 0 and line == [t["why"]],
              f"planned run: rc={r.returncode} {line} against the plan's {t['why']!r}")
    # grid.spacing = "auto" with the planned time step meets the target there (0.02: the
    # receivers stay out of the layers of the coarser spacing a looser target gets).
    rc, d, err = plan('grid.spacing="auto"', "accuracy.target=0.02", "boundary.thickness=2",
                      path=planned)
    check(rc == 0 and d and d["time_step"]["rule"] == "planned"
          and d["predicted_misfit"] <= 0.02
          and abs(d["spacing_m"] / d["recommended_spacing_m"] - 1) < 0.02
          and abs(d["recommended_dt_s"] / d["dt_s"] - 1) < 0.03,
          f"auto, planned dt: rc={rc} {d and d['time_step']} {err}")

# Bad accuracy values: one message naming the field, the value and the range.
for key, val, shown in (("warn", "-0.1", "-0.1"), ("require", "1.5", "1.5"),
                        ("target", '"abc"', '"abc"')):
    rc, _, err = plan(f"accuracy.{key}={val}")
    check(rc == 2 and f"accuracy.{key}" in err and shown in err and "(0, 1]" in err,
          f"bad accuracy.{key}={val}: rc={rc} {err!r}")

# dlm run: the warning and the refusal.
with tempfile.TemporaryDirectory() as tmp:
    base = [dlm, "run", scene, "--set", "time.duration=0.004", "--set", "snapshots.times=[]",
            "--set", f"output.folder={tmp}"]
    p = subprocess.run(base + ["--set", "accuracy.warn=0.001", "--set", "output.prefix=w"],
                       capture_output=True, text=True)
    check(p.returncode == 0, f"run with warning: rc={p.returncode} {p.stderr}")
    check("warning: predicted misfit" in p.stderr and "accuracy.warn" in p.stderr,
          f"run: no warning on stderr: {p.stderr!r}")
    n = (p.stdout + p.stderr).count("exceeds accuracy.warn")
    check(n == 1, f"run: the warning printed {n} times, not once")
    check("accuracy plan" in p.stdout, "run: prints the plan")
    try:
        import h5py
        with h5py.File(os.path.join(tmp, "w.h5"), "r") as f:
            w = f.attrs["accuracy_warning"]
            w = w.decode() if isinstance(w, bytes) else str(w)
            check("exceeds accuracy.warn" in w, f"run: HDF5 accuracy_warning {w!r}")
            check(f.attrs["predicted_misfit"] > 0.001, "run: HDF5 predicted_misfit")
    except ImportError:
        print("note: no h5py, HDF5 attributes not checked")
    p = subprocess.run(base + ["--set", "output.prefix=q"], capture_output=True, text=True)
    check(p.returncode == 0 and "warning" not in p.stderr, f"run without warning: {p.stderr!r}")
    p = subprocess.run(base + ["--set", "accuracy.require=0.001", "--set", "output.prefix=r"],
                       capture_output=True, text=True)
    check(p.returncode == 2 and "accuracy.require" in p.stderr and "grid.spacing =" in p.stderr,
          f"run refused: rc={p.returncode} {p.stderr!r}")
    check(not any(n.startswith("r.") for n in os.listdir(tmp)), "refused run wrote output")

# A heterogeneous scene (density contrast 30 below z = 50 m): dlm plan predicts at the
# dt dlm run takes, the assembled operator's Lanczos limit included, which lies below
# dt_fraction x the certified dt_max here.
with tempfile.TemporaryDirectory() as tmp:
    het = os.path.join(tmp, "het.toml")
    with open(scene) as f:
        text = f.read()
    with open(het, "w") as f:
        f.write(text + '\n[[medium]]\nname = "heavy"\nregion = "layer"\nz_top = 50.0\n'
                'z_bottom = 1.0e9\ntype = "isotropic"\nvp = 3000.0\nvs = 1730.0\n'
                'rho = 72000.0\n')
    p = subprocess.run([dlm, "plan", het, "--json"], capture_output=True, text=True)
    d = json.loads(p.stdout) if p.returncode == 0 and p.stdout.strip() else None
    check(d is not None, f"heterogeneous plan: rc={p.returncode} {p.stderr}")
    r = subprocess.run([dlm, "run", het, "--set", "time.duration=0.002", "--set",
                        "snapshots.times=[]", "--set", f"output.folder={tmp}"],
                       capture_output=True, text=True)
    line = [l for l in r.stdout.splitlines() if l.startswith("dt = ")]
    check(r.returncode == 0 and line and "assembled operator" in r.stdout,
          f"heterogeneous run: rc={r.returncode} {r.stderr}")
    if d and line:
        dt_run = float(line[0].split()[2])
        frac = float(line[0].split("(")[1].split()[0])
        check(frac < 0.499, f"heterogeneous run: dt is {frac} of dt_max, not below 0.5")
        check(abs(d["dt_s"] / dt_run - 1) < 1e-5, f"plan dt {d['dt_s']} != run dt {dt_run}")
        t = d["time_step"]
        check(t["limit"] == "assembled operator" and t["limit_s"] < 0.99 * t["dt_max_s"]
              and t["fraction_of_limit"] == 0.5 and abs(t["dt_s"] / (0.5 * t["limit_s"]) - 1)
              < 1e-5, f"heterogeneous plan: time step {t}")
    # Planned, under the assembled operator's limit.
    with open(het, "w") as f:
        f.write(text.replace("dt_fraction = 0.5", "") + '\n[[medium]]\nname = "heavy"\n'
                'region = "layer"\nz_top = 50.0\nz_bottom = 1.0e9\ntype = "isotropic"\n'
                'vp = 3000.0\nvs = 1730.0\nrho = 72000.0\n')
    rc, d, err = plan(path=het)
    check(rc == 0 and d, f"heterogeneous planned plan: rc={rc} {err}")
    if d:
        t = d["time_step"]
        check(t["limit"] == "assembled operator" and t["rule"] in ("planned", "closest")
              and 0.3 - 1e-12 <= t["fraction_of_limit"] <= 0.9 + 1e-12
              and abs(t["dt_s"] / (t["fraction_of_limit"] * t["limit_s"]) - 1) < 1e-5,
              f"heterogeneous planned: {t}")

for f in failures:
    print("FAIL:", f)
print("cli_plan:", "FAILED" if failures else "all checks passed")
sys.exit(1 if failures else 0)
