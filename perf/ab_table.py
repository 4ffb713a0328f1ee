"""Two dlm_bench CSVs (perf/run_ab.sh) side by side: per configuration the
median over runs of each run's median MLUPS, and the best repeat of all runs
(the least disturbed by other load on a shared host), with B/A for both."""
import csv
import statistics
import sys


def read(path):
    runs = {}
    with open(path) as f:
        for row in csv.reader(f):
            if not row or row[0] == "space":
                continue
            key = tuple(row[:6])  # space, threads, scalar, medium, kernel, n
            runs.setdefault(key, []).append((float(row[7]), float(row[13])))
    return runs


a, b = read(sys.argv[1]), read(sys.argv[2])
print("| space | threads | scalar | medium | kernel | n | runs | A median | B median | B/A | "
      "A best | B best | B/A best |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for key in sorted(a, key=lambda k: (k[0], k[1], k[3], k[2], int(k[5]))):
    if key not in b:
        continue
    ma = statistics.median(r[0] for r in a[key])
    mb = statistics.median(r[0] for r in b[key])
    ba, bb = max(r[1] for r in a[key]), max(r[1] for r in b[key])
    print(f"| {' | '.join(key)} | {min(len(a[key]), len(b[key]))} | {ma:.2f} | {mb:.2f} | "
          f"{mb / ma:.3f} | {ba:.2f} | {bb:.2f} | {bb / ba:.3f} |")
