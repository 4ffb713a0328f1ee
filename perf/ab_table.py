"""Median MLUPS per configuration of two dlm_bench CSVs (perf/run_ab.sh) and B/A."""
import csv
import statistics
import sys


def read(path):
    runs = {}
    with open(path) as f:
        for row in csv.reader(f):
            if not row or row[0] == "space":
                continue
            space, threads, scalar, rep, kernel, n = row[:6]
            runs.setdefault((space, threads, scalar, rep, kernel, n), []).append(float(row[7]))
    return runs


a, b = read(sys.argv[1]), read(sys.argv[2])
print("| space | threads | scalar | medium | kernel | n | A MLUPS | B MLUPS | B/A |")
print("|---|---|---|---|---|---|---|---|---|")
for key in sorted(a, key=lambda k: (k[0], k[1], k[3], k[2], int(k[5]))):
    if key not in b:
        continue
    ma, mb = statistics.median(a[key]), statistics.median(b[key])
    print(f"| {' | '.join(key)} | {ma:.2f} | {mb:.2f} | {mb / ma:.3f} |")
