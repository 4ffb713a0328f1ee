#!/usr/bin/env python3
"""The planner's echo term against measured echoes (issue 34): each scene is
run twice, with its boundaries and in a box so much larger that no face echoes
before the end, and the receivers' relative L2 difference (the measured echo)
is set beside `dlm plan --json`'s echo per receiver. Nothing in the planner
was fitted to these runs.

    perf/echo_validation.py DLM [--media iso,vti30,igel-paper,igel] [--spacings 5,4]
                            [--layers default,thin,surface] [--source force|explosion]
                            [--duration S] [--csv FILE]

layers: default (no [boundary] table: the octahedral PML sized in wavelengths
over isotropic media, the 30-site sponge over anisotropic ones), thin (a
6-site sponge), surface (a free surface on top, the default layers elsewhere).
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

try:
    import h5py
    import numpy as np
except ImportError:  # Debian's python3 has them
    if sys.executable != "/usr/bin/python3" and os.path.exists("/usr/bin/python3"):
        os.execv("/usr/bin/python3", ["/usr/bin/python3"] + sys.argv)
    raise

MEDIA = {
    "iso": 'type = "isotropic"\nvp = 3000.0\nvs = 1730.0\nrho = 2000.0',
    "vti30": 'type = "vti"\nvp0 = 3000.0\nvs0 = 1500.0\nrho = 2200.0\nepsilon = 0.2\n'
             'delta = 0.1\ngamma = 0.15\ntilt = 30.0',
    "igel-paper": 'type = "igel1995"\nvp = 3000.0\nrho = 2000.0\norder = "paper"',
    "igel": 'type = "igel1995"\nvp = 3000.0\nrho = 2000.0',
}
E, F0, DURATION, R = 560.0, 20.0, 0.22, 75.0  # box (m), Ricker (Hz), record (s), offset (m)
PAD = 360.0  # the echo-free box's extra margin on each side (m); set from the record in main()
V_FAST = 3600.0  # m/s, above every medium's fastest qP here
DIRECTIONS = {"[100]": (1, 0, 0), "[110]": (1, 1, 0), "[111]": (1, 1, 1),
              "off": (0.36, -0.48, 0.8), "[00-1]": (0, 0, -1)}


SOURCES = {
    "force": 'type = "force"\ndirection = [0.3, -0.4, 0.866]\namplitude = 1e9',
    # P waves alone: no S wave to convert into P at the layers' rigid walls.
    "explosion": 'type = "moment"\nmoment = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0]\namplitude = 1e9',
}


def scene(medium, a, layers, big, folder, prefix, source="force"):
    surface = layers == "surface"
    lo = [-PAD if big else 0.0] * 3
    ext = [E + 2 * PAD if big else E] * 3
    if surface:  # the free surface stays at z = 0; the big box grows down only
        lo[2] = 0.0
        ext[2] = E + PAD if big else E
    pts = [int(math.ceil(x / a - 1e-9)) + 1 for x in ext]
    pts = [p + p % 2 for p in pts]
    src = (E / 2, E / 2, 110.0 if surface else E / 2)
    text = (f"[grid]\nspacing = {a}\npoints = [{pts[0]}, {pts[1]}, {pts[2]}]\n"
            f"origin = [{lo[0]}, {lo[1]}, {lo[2]}]\n[time]\nduration = {DURATION}\n"
            "dt_fraction = 0.9\n"  # one dt for both boxes (the plan would see their echoes)
            f"[[medium]]\n{MEDIA[medium]}\n[[source]]\n{SOURCES[source]}\n"
            f"position = [{src[0]}, {src[1]}, {src[2]}]\nwavelet = \"ricker\"\nf0 = {F0}\n")
    for name, d in DIRECTIONS.items():
        n = math.sqrt(sum(x * x for x in d))
        x = [src[i] + R * d[i] / n for i in range(3)]
        if surface and d[2] < 0:
            x[2] = 30.0  # 80 m above the source, 30 m below the surface
        text += f"[[receiver]]\nname = \"{name}\"\nposition = [{x[0]}, {x[1]}, {x[2]}]\n"
    if layers == "thin":
        text += '[boundary]\nabsorber = "sponge"\nthickness = 6\n'
    if surface:
        text += "[boundary]\nfree_surface = true\n"
    text += f'[output]\nfolder = "{folder}"\nprefix = "{prefix}"\n'
    path = os.path.join(folder, prefix + ".toml")
    with open(path, "w") as f:
        f.write(text)
    return path


def traces(path):
    with h5py.File(path, "r") as h:
        return h["receivers/displacement"][()], [n.decode() if isinstance(n, bytes) else n
                                                 for n in h["receivers/names"][()]]


def main():
    global DURATION, PAD
    ap = argparse.ArgumentParser()
    ap.add_argument("dlm")
    ap.add_argument("--media", default="iso,vti30,igel-paper,igel")
    ap.add_argument("--spacings", default="5,4")
    ap.add_argument("--layers", default="default,thin,surface")
    ap.add_argument("--source", default="force", choices=sorted(SOURCES))
    ap.add_argument("--duration", type=float, default=0.22,
                    help="record length (s); the larger box grows so that its faces stay silent")
    ap.add_argument("--csv", default="")
    args = ap.parse_args()
    DURATION = args.duration
    # The larger box's nearest echo (off a face beyond its 150 m layer, back to a
    # receiver R from the source) arrives after the record ends.
    PAD = max(360.0, ((DURATION - 1.2 / F0) * V_FAST + R) / 2 - E / 2 + 150 + 20)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for medium in args.media.split(","):
            for a in [float(x) for x in args.spacings.split(",")]:
                refs = {}
                for layers in args.layers.split(","):
                    big_kind = "surface" if layers == "surface" else "open"
                    if big_kind not in refs:
                        pre = f"{medium}_{a}_big_{big_kind}"
                        p = subprocess.run([args.dlm, "run", scene(medium, a, layers, True, tmp,
                                                                   pre, args.source)],
                                           capture_output=True, text=True)
                        if p.returncode != 0:
                            sys.exit(f"{pre}: rc {p.returncode}\n{p.stderr[-2000:]}")
                        refs[big_kind] = traces(os.path.join(tmp, pre + ".h5"))
                    pre = f"{medium}_{a}_{layers}"
                    path = scene(medium, a, layers, False, tmp, pre, args.source)
                    plan = subprocess.run([args.dlm, "plan", path, "--json"], capture_output=True,
                                          text=True)
                    if plan.returncode != 0:
                        sys.exit(f"{pre}: plan rc {plan.returncode}\n{plan.stderr[-2000:]}")
                    d = json.loads(plan.stdout)
                    p = subprocess.run([args.dlm, "run", path], capture_output=True, text=True)
                    if p.returncode != 0:
                        sys.exit(f"{pre}: rc {p.returncode}\n{p.stderr[-2000:]}")
                    layer = [l for l in p.stdout.splitlines() if l.startswith("absorbing layers")]
                    u, names = traces(os.path.join(tmp, pre + ".h5"))
                    ref, _ = refs[big_kind]
                    for i, name in enumerate(names):
                        measured = float(np.sqrt(((u[i] - ref[i]) ** 2).sum()
                                                 / (ref[i] ** 2).sum()))
                        r = d["receivers"][i]
                        e = r["echo"]
                        ratio = e["misfit"] / measured if measured > 0 else math.inf
                        rows.append((medium, a, layers, name, measured, e["misfit"], ratio,
                                     e["face"], e["wave"], e["angle_deg"]))
                        print(f"{medium:10s} a {a:4.1f} {layers:8s} {name:7s} measured echo "
                              f"{measured:.4f} predicted {e['misfit']:.4f} ratio {ratio:5.2f} "
                              f"(largest: {e['wave']} off {e['face']} at "
                              f"{e['angle_deg']:.0f} deg)", flush=True)
                    if layer:
                        print(f"    {layer[0][:160]}", flush=True)
    # The measure over receivers whose measured echo is 0.01-0.5.
    sel = [r for r in rows if 0.01 <= r[4] <= 0.5]
    within = sum(1 for r in sel if 1 / 1.5 <= r[6] <= 1.5)
    under2 = sum(1 for r in sel if r[6] < 0.5)
    print(f"receivers with a measured echo of 0.01-0.5: {len(sel)}; within 1.5x: {within} "
          f"({100 * within / max(1, len(sel)):.0f} %); under-predicted by more than 2x: {under2}")
    if args.csv:
        with open(args.csv, "w") as f:
            f.write("medium,spacing_m,layers,receiver,measured_echo,predicted_echo,ratio,face,"
                    "wave,angle_deg\n")
            for r in rows:
                f.write(",".join(str(x) for x in r) + "\n")


if __name__ == "__main__":
    main()
