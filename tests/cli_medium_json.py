#!/usr/bin/env python3
"""`dlm medium --json`: the documented keys, and the verdicts of three media."""
import json
import subprocess
import sys

dlm = sys.argv[1]


def medium(*args):
    p = subprocess.run([dlm, "medium", "--json", *args], capture_output=True, text=True)
    return p.returncode, (json.loads(p.stdout) if p.stdout.strip() else None), p.stderr


failures = []
rc, d, _ = medium("--iso", "3000,1700,2400", "--ppw", "10,20")
keys = {"stable", "min_eig_ratio", "dt_max_s", "courant", "coefficients", "phase_error"}
if rc != 0 or not keys <= set(d):
    failures.append(f"iso: rc={rc}, keys={sorted(d) if d else None}")
else:
    if len(d["coefficients"]) != 21:
        failures.append("iso: coefficients must have 21 entries")
    if round(d["courant"], 3) != 1.069:
        failures.append(f"iso: courant {d['courant']} != 1.069")
    # dt_max = courant * a / vp (a = 5 m default)
    if abs(d["dt_max_s"] / (d["courant"] * 5.0 / 3000.0) - 1) > 1e-7:
        failures.append("iso: dt_max inconsistent with the Courant number")
    for ppw in ("10", "20"):
        for w in ("qP", "qS1", "qS2"):
            if not {"max", "mean"} <= set(d["phase_error"][ppw][w]):
                failures.append(f"iso: phase_error[{ppw}][{w}] lacks max/mean")
    if not -0.029 < d["phase_error"]["10"]["qP"]["max"] < -0.021:
        failures.append("iso: qP error at 10 ppw outside -2.1..-2.9 %")

rc, d, _ = medium("--vti", "3000,1000,2000,0.4,0,0")
if rc != 1 or d is None or d["stable"] is not False or d["min_eig_ratio"] >= 0:
    failures.append(f"unstable VTI: rc={rc}, stable={d and d['stable']}")

rc, d, err = medium("--iso", "3000,2900,2000")
if rc != 2 or "vs" not in err:
    failures.append(f"vs >= vp*sqrt(3/4): rc={rc}, stderr={err!r}")

for f in failures:
    print("FAIL:", f)
print("cli_medium_json:", "FAILED" if failures else "all checks passed")
sys.exit(1 if failures else 0)
