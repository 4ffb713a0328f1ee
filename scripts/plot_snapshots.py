#!/usr/bin/env python3
"""Plot a dlm snapshot as a 3x3 figure (like the paper's Figure 4).

Usage: plot_snapshots.py FILE.h5 [--time-index N] [-o PNG]

Rows are the planes xy, xz, yz; columns the displacement components ux, uy,
uz. Each panel shows /snapshots/<plane>/<field>/<index> with the plane's
coordinates in m and a symmetric colour scale clipped at the 99th percentile
of |u| (so that the source's near field does not wash out the wavefronts).
A missing plane or field leaves its panel blank with a note.
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402

try:
    import h5py
    import numpy as np
except ImportError as e:
    sys.exit(f"plot_snapshots.py: needs h5py and numpy ({e}); on Debian: "
             "apt-get install python3-h5py python3-numpy python3-matplotlib")

PLANES = ("xy", "xz", "yz")
FIELDS = ("ux", "uy", "uz")


def available_indices(f):
    idx = set()
    for plane in PLANES:
        for field in FIELDS:
            path = f"snapshots/{plane}/{field}"
            if path in f:
                idx.update(int(k) for k in f[path].keys())
    return sorted(idx)


def dataset_name(group, index):
    # Written zero-padded (000010); accept any padding.
    for k in group.keys():
        if int(k) == index:
            return k
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("file", help="PREFIX.h5 written by dlm")
    ap.add_argument("--time-index", type=int, default=None,
                    help="snapshot index to plot (default: the last one)")
    ap.add_argument("-o", "--output", default=None,
                    help="PNG to write (default: FILE stem + _snapshots.png)")
    args = ap.parse_args()

    try:
        f = h5py.File(args.file, "r")
    except OSError as e:
        sys.exit(f"plot_snapshots.py: cannot open '{args.file}' as HDF5 ({e})")
    with f:
        indices = available_indices(f)
        if not indices:
            sys.exit(f"plot_snapshots.py: '{args.file}' has no ux/uy/uz snapshots "
                     "of the planes xy, xz, yz")
        index = indices[-1] if args.time_index is None else args.time_index
        if index not in indices:
            sys.exit(f"plot_snapshots.py: --time-index {index} not in the file; "
                     f"available: {', '.join(map(str, indices))}")
        if int(f.attrs.get("complete", 0)) != 1:
            print(f"plot_snapshots.py: warning: '{args.file}' is incomplete "
                  "(complete != 1)", file=sys.stderr)

        fig, axes = plt.subplots(3, 3, figsize=(13, 11), constrained_layout=True)
        for r, plane in enumerate(PLANES):
            for c, field in enumerate(FIELDS):
                ax = axes[r, c]
                group = f.get(f"snapshots/{plane}/{field}")
                name = dataset_name(group, index) if group is not None else None
                if name is None:
                    ax.set_axis_off()
                    ax.text(0.5, 0.5, f"no {field} on {plane}\nat index {index}",
                            ha="center", va="center", transform=ax.transAxes)
                    continue
                d = group[name]
                data = d[()].astype(np.float64)  # [na][nb]
                a = f[f"snapshots/{plane}/coord_a"][()]
                b = f[f"snapshots/{plane}/coord_b"][()]
                t = float(d.attrs.get("time", np.nan))
                finite = np.abs(data[np.isfinite(data)])
                vmax = float(np.percentile(finite, 99)) if finite.size else 0.0
                if vmax <= 0.0:
                    vmax = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
                # Axis a horizontal, b vertical: transpose [a][b] to rows = b.
                # Half-cell padding so pixels centre on the grid points.
                da = (a[-1] - a[0]) / max(len(a) - 1, 1) / 2
                db = (b[-1] - b[0]) / max(len(b) - 1, 1) / 2
                im = ax.imshow(data.T, origin="lower", cmap="seismic", vmin=-vmax,
                               vmax=vmax, aspect="equal", interpolation="nearest",
                               extent=(a[0] - da, a[-1] + da, b[0] - db, b[-1] + db))
                if plane[1] == "z":
                    ax.invert_yaxis()  # depth down, as in the paper
                ax.set_xlabel(f"{plane[0]} (m)")
                ax.set_ylabel(f"{plane[1]} (m)")
                through = d.attrs.get("through")
                normal = ({"x", "y", "z"} - set(plane)).pop()
                sub = f"{normal} = {float(through):g} m" if through is not None else ""
                ax.set_title(f"{field}, {plane} plane, t = {t:.3f} s\n{sub}", fontsize=10)
                cb = fig.colorbar(im, ax=ax, shrink=0.85)
                cb.set_label(f"{field} ({d.attrs.get('units', 'm')})")
                cb.formatter.set_powerlimits((-2, 3))
                cb.update_ticks()
        out = args.output or os.path.splitext(args.file)[0] + "_snapshots.png"
        fig.suptitle(f"{os.path.basename(args.file)}, snapshot {index}")
        fig.savefig(out, dpi=110)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
