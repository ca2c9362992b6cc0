#!/usr/bin/env python3
"""Plots of a traytwin campaign directory (traytwin report calls this after writing parts.csv).

success_vs_tilt.png: success rate against the settled tilt, 1-degree bins, with 95 % Wilson
intervals; errors.png: histograms of the grasp-point and axis errors; heatmap.png: success rate
over the first two swept keys (sweeps only). Needs Debian's python3-matplotlib.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def wilson(s, n, z=1.959963984540054):
    if n == 0:
        return 0.0, 1.0
    p = s / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def main(directory):
    with open(os.path.join(directory, "parts.csv"), newline="") as f:
        reader = csv.DictReader(f)
        keys = [k for k in reader.fieldnames
                if k not in ("config", "seed", "cell", "row", "col", "tilt_deg", "success", "reason",
                             "grasp_error_mm", "axis_error_deg", "cycle_time_s")]
        rows = list(reader)
    if not rows:
        print("plot_report: no parts to plot", file=sys.stderr)
        return 0

    bins = {}
    for r in rows:
        b = int(float(r["tilt_deg"]))
        s, n = bins.get(b, (0, 0))
        bins[b] = (s + int(r["success"]), n + 1)
    xs = sorted(bins)
    rate = [bins[b][0] / bins[b][1] for b in xs]
    lo = [max(0.0, rate[i] - wilson(*bins[b])[0]) for i, b in enumerate(xs)]
    hi = [max(0.0, wilson(*bins[b])[1] - rate[i]) for i, b in enumerate(xs)]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.errorbar([b + 0.5 for b in xs], [100 * r for r in rate], yerr=[[100 * v for v in lo], [100 * v for v in hi]],
                fmt="o-", capsize=3)
    ax.set_xlabel("settled tilt (deg)")
    ax.set_ylabel("parts picked (%)")
    ax.set_title("success rate against tilt (95 % intervals)")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(directory, "success_vs_tilt.png"), dpi=100)
    plt.close(fig)

    grasp = [float(r["grasp_error_mm"]) for r in rows if r["grasp_error_mm"]]
    axis = [float(r["axis_error_deg"]) for r in rows if r["axis_error_deg"]]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.5))
    a1.hist(grasp, bins=40)
    a1.set_xlabel("grasp point to true axis (mm)")
    a1.set_ylabel("parts")
    a2.hist(axis, bins=40)
    a2.set_xlabel("axis error (deg)")
    fig.tight_layout()
    fig.savefig(os.path.join(directory, "errors.png"), dpi=100)
    plt.close(fig)

    if len(keys) >= 2:
        kx, ky = keys[0], keys[1]
        vx = sorted({r[kx] for r in rows}, key=lambda v: float(v) if v.replace(".", "", 1).lstrip("-").isdigit() else v)
        vy = sorted({r[ky] for r in rows}, key=lambda v: float(v) if v.replace(".", "", 1).lstrip("-").isdigit() else v)
        grid = [[None] * len(vx) for _ in vy]
        counts = {}
        for r in rows:
            s, n = counts.get((r[kx], r[ky]), (0, 0))
            counts[(r[kx], r[ky])] = (s + int(r["success"]), n + 1)
        for (x, y), (s, n) in counts.items():
            grid[vy.index(y)][vx.index(x)] = 100 * s / n
        fig, ax = plt.subplots(figsize=(1.2 * len(vx) + 3, 0.8 * len(vy) + 2))
        im = ax.imshow([[v if v is not None else float("nan") for v in row] for row in grid], origin="lower",
                       cmap="RdYlGn", vmin=min(v for row in grid for v in row if v is not None), vmax=100)
        ax.set_xticks(range(len(vx)), vx)
        ax.set_yticks(range(len(vy)), vy)
        ax.set_xlabel(kx)
        ax.set_ylabel(ky)
        for j, row in enumerate(grid):
            for i, v in enumerate(row):
                if v is not None:
                    ax.text(i, j, f"{v:.1f}", ha="center", va="center", fontsize=8)
        fig.colorbar(im, label="parts picked (%)")
        fig.tight_layout()
        fig.savefig(os.path.join(directory, "heatmap.png"), dpi=100)
        plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
