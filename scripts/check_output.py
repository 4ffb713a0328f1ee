#!/usr/bin/env python3
"""Check a dlm output file: complete, consistent receiver shapes, finite values.

Usage: check_output.py FILE.h5

Exit status 0 and a one-paragraph summary when the file is sound; 1 with the
list of problems otherwise; 2 when the file cannot be read at all.
"""
import argparse
import sys

try:
    import h5py
    import numpy as np
except ImportError as e:  # say which package, not a bare traceback
    sys.exit(f"check_output.py: needs h5py and numpy ({e}); on Debian: "
             "apt-get install python3-h5py python3-numpy")


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def check(path):
    problems = []
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        print(f"check_output.py: cannot open '{path}' as HDF5 ({e})", file=sys.stderr)
        return 2
    with f:
        complete = f.attrs.get("complete")
        if complete is None:
            problems.append("root attribute 'complete' is missing")
        elif int(complete) != 1:
            problems.append(f"complete = {int(complete)}: the run did not finish "
                            "(only finish() sets it to 1)")

        nr = nt = None
        if "receivers" in f:
            r = f["receivers"]
            missing = [n for n in ("names", "positions", "time", "displacement")
                       if n not in r]
            for name in missing:
                problems.append(f"/receivers/{name} is missing")
            if not missing:
                nr = r["names"].shape[0]
                nt = r["time"].shape[0]
                want = {"positions": (nr, 3), "displacement": (nr, 3, nt),
                        "velocity": (nr, 3, nt)}
                for name, shape in want.items():
                    if name in r and r[name].shape != shape:
                        problems.append(f"/receivers/{name} has shape {r[name].shape}, "
                                        f"expected {shape} from {nr} names and {nt} times")
                t = r["time"][()]
                if nt > 1 and not np.all(np.diff(t) > 0):
                    problems.append("/receivers/time is not strictly increasing")

        # Every numeric dataset anywhere must be finite.
        counts = {"datasets": 0, "values": 0}
        snapshots = {}
        peak = {}

        def visit(name, obj):
            if not isinstance(obj, h5py.Dataset) or obj.dtype.kind not in "fiu":
                return
            data = obj[()]
            counts["datasets"] += 1
            counts["values"] += data.size
            bad = int(np.count_nonzero(~np.isfinite(data))) if data.dtype.kind == "f" else 0
            if bad:
                problems.append(f"/{name} has {bad} NaN/Inf values of {data.size}")
            parts = name.split("/")
            if parts[0] == "snapshots" and len(parts) == 4:
                group, field = parts[1], parts[2]
                snapshots.setdefault(group, set()).add(field)
                if data.size and not bad:
                    peak[field] = max(peak.get(field, 0.0), float(np.max(np.abs(data))))

        f.visititems(visit)

        version = text(f.attrs.get("dlm_version", "unknown"))
        summary = [f"{path}: dlm {version}, complete = {int(complete) if complete is not None else '?'},",
                   f"{counts['datasets']} numeric datasets with {counts['values']} values."]
        if nr is not None:
            names = [text(n) for n in f["receivers/names"][()]]
            shown = ", ".join(names[:5]) + (", ..." if len(names) > 5 else "")
            t = f["receivers/time"][()]
            span = f"{t[0]:.6g} to {t[-1]:.6g} s" if nt else "no samples"
            vel = "with" if "velocity" in f["receivers"] else "without"
            summary.append(f"{nr} receivers ({shown}), {nt} samples from {span}, "
                           f"{vel} velocity.")
        else:
            summary.append("No receivers.")
        if snapshots:
            groups = "; ".join(f"{g}: {', '.join(sorted(fl))}" for g, fl in sorted(snapshots.items()))
            n = sum(len(f['snapshots'][g][fl]) for g, fls in snapshots.items() for fl in fls)
            summary.append(f"{n} snapshots ({groups}).")
            summary.append("Peak |value|: " + ", ".join(
                f"{k} {v:.3g}" for k, v in sorted(peak.items())) + ".")
        else:
            summary.append("No snapshots.")

    if problems:
        print(f"check_output.py: '{path}' FAILED:", file=sys.stderr)
        for p in problems:
            print(f"  - {p}", file=sys.stderr)
        return 1
    print(" ".join(summary) + " All values finite.")
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", help="PREFIX.h5 written by dlm")
    args = ap.parse_args()
    return check(args.file)


if __name__ == "__main__":
    sys.exit(main())
