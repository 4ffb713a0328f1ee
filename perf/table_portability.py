#!/usr/bin/env python3
"""The performance-portability table from a dlm_bench CSV (perf/run_portability.sh):
MLUPS and the fraction of each platform's roofline per kernel family, space and
medium, and the performance-portability score of each (family, medium, scalar):
the harmonic mean of the roofline efficiencies over the platforms measured
(Pennycook, Sewall and Lee 2016); a family that cannot run on one of those
platforms (host rows on a GPU) scores 0 over the set that includes it.
Rewrites the text between the markers in RESULTS.md."""
import csv
import datetime
import platform
import subprocess
import sys

src, md, command = sys.argv[1:4]
rows = list(csv.DictReader(open(src)))
for r in rows:
    mem = float(r["stream_gbs"]) * 1e3 / float(r["bytes_per_update"])
    comp = float(r["peak_gflops"]) * 1e3 / float(r["flops_per_update"])
    r["roof"] = min(mem, comp)
    r["eff"] = float(r["mlups"]) / r["roof"]
    r["platform"] = r["space"] + ("" if r["space"] == "Cuda" else f" {r['threads']} thr")

platforms = sorted({r["platform"] for r in rows})
keys = sorted({(r["family"], r["representation"], r["scalar"]) for r in rows})
try:
    cpu = [l for l in open("/proc/cpuinfo") if l.startswith("model name")][0].split(":", 1)[1].strip()
except (OSError, IndexError):
    cpu = platform.processor()
try:
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                         text=True).stdout.strip()
except OSError:
    rev = "?"
sizes = sorted({r["n"] for r in rows}, key=int)

out = [
    f"Command: `{command}`; machine: {cpu}; commit {rev}; "
    f"{datetime.date.today().isoformat()}; size {', '.join(s + '^3' for s in sizes)}. "
    "Build: Release, -O3 -march=native -mno-avx512f (scripts/setup.sh). Efficiency = MLUPS / "
    "roofline, the roofline from the same program's STREAM triad and peak-flops runs "
    "and the kernel's bytes and flops per update (perf/bench.cpp `cost`).",
    "",
    "| family | medium | scalar | " + " | ".join(f"{p}: MLUPS (eff.)" for p in platforms)
    + " | PP score |",
    "|---|---|---|" + "---|" * len(platforms) + "---|",
]
for fam, rep, scalar in keys:
    cells, effs = [], []
    for p in platforms:
        sel = [r for r in rows if (r["family"], r["representation"], r["scalar"], r["platform"])
               == (fam, rep, scalar, p)]
        if sel:
            r = sel[0]
            cells.append(f"{float(r['mlups']):.1f} ({100 * r['eff']:.0f} %)")
            effs.append(r["eff"])
        else:
            cells.append("n/a")
            effs.append(0.0)
    pp = 0.0 if min(effs) <= 0 else len(effs) / sum(1 / e for e in effs)
    out.append(f"| {fam} | {rep} | {scalar} | " + " | ".join(cells) + f" | {100 * pp:.0f} % |")

text = open(md).read()
begin, end = "<!-- portability:begin -->", "<!-- portability:end -->"
block = begin + "\n" + "\n".join(out) + "\n" + end
if begin in text:
    a, b = text.index(begin), text.index(end) + len(end)
    text = text[:a] + block + text[b:]
else:
    text += "\n## Performance portability\n\n" + block + "\n"
open(md, "w").write(text)
print("\n".join(out))
