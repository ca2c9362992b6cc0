#!/usr/bin/env python3
"""Fits the parametric `d415` depth model to the `stereo` model's statistics.

The stereo model renders the IR pair and matches it as a D415 does; the d415 model draws its
errors from a few parameters and is fifty times faster, so campaigns use it. This script
measures both on `traytwin sensor-report`'s bench (a wall turned 10 deg, a grid of parts standing
out of a board) at a few distances and several seeds, and sets each d415 parameter from the
statistic it governs:

  camera.noise.correlation_px  the noise correlation of samples 1, 2, 4 and 8 px apart: a box
                               window of side W shares noise as 1 - k / W (least squares, W odd)
  camera.noise.dropout         the wall's fill rate: 1 - fill (the d415 drops nothing else there)
  camera.noise.fattening_px    the edge fattening: the least largest relative difference over the
                               distances (ternary search)
  camera.noise.dark_dropout    the fill on the parts, where the stereo model's is lower than the
                               d415 model's without it (bisection), else 0
  camera.noise.edge_dropout    the fill on the board around the parts, likewise
  camera.noise.window_px       the window over which the d415 model blends a pixel's disparity
                               with its neighbours' (a part about as wide reads drawn toward
                               what surrounds it): the matcher's effective window, which widens
                               the edges it does not resolve, so fitted with the fattening: the
                               odd window from W up whose least largest fattening difference is
                               least
  camera.noise.texture_px      how unevenly that window weighs its pixels: the stereo head's
                               dot spacing (camera.stereo.dot_spacing_px), taken from the scene

camera.noise.subpixel_px stays Intel's figure: the report prints both models' plane RMS beside
Intel's formula, and the script only checks that they agree.

Prints each statistic of both models at each distance, the relative difference and whether it
is within --tolerance, and writes DIR/fitted_noise.yaml (a `camera: noise:` block to paste into
a scene) and DIR/fit.json. Exits 1 when a statistic is out of tolerance.

  scripts/fit_depth_model.py --scene scenes/default.yaml --out out/fit
"""

import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
LAGS = ["1px", "2px", "4px", "8px"]
FITTED = ["correlation_px", "dropout", "fattening_px", "dark_dropout", "edge_dropout", "window_px", "texture_px"]


def report(args, model, settings, tag):
    """Mean over seeds of the sensor report's rows for `model`, by distance."""
    rows_by_distance = {}
    for seed in args.seeds:
        out = os.path.join(args.out, "runs", f"{model}_{tag}_seed{seed}")
        cmd = [args.traytwin, "sensor-report", "--scene", args.scene, "--seed", str(seed),
               "--models", model, "--distances-mm", ",".join(str(d) for d in args.distances_mm),
               "--out", out, "--bench-only"]
        for key, value in settings.items():
            cmd += ["--set", f"camera.noise.{key}={value}"]
        done = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if done.returncode != 0:
            sys.exit(f"fit_depth_model: {' '.join(cmd)} failed:\n{done.stdout}")
        with open(os.path.join(out, "sensor_report.json")) as f:
            for row in json.load(f)["models"][model]:
                rows_by_distance.setdefault(row["distance_mm"], []).append(row)
    figures = {}
    for distance, rows in rows_by_distance.items():
        mean = lambda key: sum(r[key] for r in rows) / len(rows)
        figures[distance] = {
            "plane_rms_mm": mean("plane_rms_mm"),
            "plane_fill_rate": mean("plane_fill_rate"),
            "part_fill_rate": mean("part_fill_rate"),
            "board_fill_rate": mean("board_fill_rate"),
            "edge_fattening_px": mean("edge_fattening_px"),
            "correlation": {lag: sum(r["noise_correlation"][lag] for r in rows) / len(rows) for lag in LAGS},
        }
    return figures


def fit_correlation(stereo):
    best = None
    for side in range(1, 32, 2):
        err = 0.0
        for fig in stereo.values():
            for lag in LAGS:
                k = int(lag[:-2])
                err += (fig["correlation"][lag] - max(0.0, 1.0 - k / side)) ** 2
        if best is None or err < best[0]:
            best = (err, side)
    return best[1]


def bisect(measure, target, lo, hi, increasing, steps):
    """The parameter in [lo, hi] whose measured figure is nearest `target` (monotone figure)."""
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        above = measure(mid) > target
        if above == increasing:
            hi = mid
        else:
            lo = mid
    return round(0.5 * (lo + hi), 3)


def least_largest(measure, lo, hi, steps):
    """The parameter in [lo, hi] whose largest |relative difference| over the distances is least:
    each distance's difference grows with it, so the largest of their sizes falls, then rises
    (ternary search)."""
    for _ in range(steps):
        a, b = lo + (hi - lo) / 3, hi - (hi - lo) / 3
        if max(abs(x) for x in measure(a)) <= max(abs(x) for x in measure(b)):
            hi = b
        else:
            lo = a
    return round(0.5 * (lo + hi), 3)


def relatives(d415, stereo, key):
    """(d415 - stereo) / stereo at each distance."""
    return [(d415[d][key] - stereo[d][key]) / stereo[d][key] for d in stereo]


def mean_relative(d415, stereo, key):
    """Mean over distances of (d415 - stereo) / stereo."""
    return sum((d415[d][key] - stereo[d][key]) / stereo[d][key] for d in stereo) / len(stereo)


def stereo_key(args, key):
    """camera.stereo.KEY of the scene, defaults filled in by `traytwin scene`."""
    text = subprocess.run([args.traytwin, "scene", "--scene", args.scene], check=True, capture_output=True,
                          text=True).stdout
    section = ""
    for line in text.splitlines():
        stripped = line.split("#")[0].rstrip()
        if stripped and not stripped.startswith(" "):
            section = stripped.rstrip(":")
        elif stripped.strip() == "stereo:":
            section += ".stereo"
        elif section == "camera.stereo" and stripped.strip().startswith(key + ":"):
            return float(stripped.split(":")[1])
    raise SystemExit(f"{args.scene}: no camera.stereo.{key} in `traytwin scene`'s output")


def dot_spacing(args):
    return stereo_key(args, "dot_spacing_px")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", default=os.path.join(HERE, "..", "scenes", "default.yaml"))
    parser.add_argument("--out", default="out/fit_depth_model")
    parser.add_argument("--traytwin", default=os.path.join(HERE, "..", "build", "apps", "traytwin"))
    parser.add_argument("--distances-mm", default="600,1000,1500")
    parser.add_argument("--seeds", default="1,2,3")
    parser.add_argument("--tolerance", type=float, default=0.2, help="relative tolerance per statistic")
    args = parser.parse_args()
    args.distances_mm = [int(d) for d in args.distances_mm.split(",")]
    args.seeds = [int(s) for s in args.seeds.split(",")]
    os.makedirs(args.out, exist_ok=True)

    stereo = report(args, "stereo", {}, "reference")
    window = fit_correlation(stereo)
    settings = {"correlation_px": window,
                "dropout": round(1 - sum(f["plane_fill_rate"] for f in stereo.values()) / len(stereo), 4),
                "fattening_px": 0.0, "dark_dropout": 0.0, "edge_dropout": 0.0,
                "window_px": window, "texture_px": dot_spacing(args)}
    runs = [0]

    def measure(key, value, figure):
        runs[0] += 1
        trial = dict(settings, **{key: value})
        return mean_relative(report(args, "d415", trial, f"{key}_{runs[0]}"), stereo, figure)

    # over camera.noise.fattening_px's allowed range, the largest difference least: the width
    # widens the steps the window resolves (near), the window's blend widens the others (far)
    def fattening(v):
        runs[0] += 1
        trial = dict(settings, fattening_px=v)
        return relatives(report(args, "d415", trial, f"fattening_px_{runs[0]}"), stereo, "edge_fattening_px")

    # the window's blend widens the steps it does not resolve (far), so the window comes from the
    # fattening too: with the width fitted at the correlation's window, each odd window from
    # there to the largest (21) is tried and the least largest difference kept, and the width
    # is fitted again at that window
    settings["fattening_px"] = least_largest(fattening, 0.0, 4.5, steps=10)

    def largest(w):
        runs[0] += 1
        trial = dict(settings, window_px=w)
        return max(abs(x) for x in relatives(report(args, "d415", trial, f"window_px_{runs[0]}"), stereo,
                                             "edge_fattening_px"))

    settings["window_px"] = min(range(window, 22, 2), key=largest)
    settings["fattening_px"] = least_largest(fattening, 0.0, 4.5, steps=10)
    for key, figure in (("dark_dropout", "part_fill_rate"), ("edge_dropout", "board_fill_rate")):
        if measure(key, 0.0, figure) > 0:  # the d415 model fills more there than the stereo model
            settings[key] = bisect(lambda v: measure(key, v, figure), 0.0, 0.0, 1.0, increasing=False, steps=8)

    d415 = report(args, "d415", settings, "fitted")
    statistics = ["plane_rms_mm", "plane_fill_rate", "part_fill_rate", "board_fill_rate", "edge_fattening_px"]
    rows, worst = [], 0.0
    print(f"fitted: {settings}")
    print(f"{'statistic':<20} {'distance':>8} {'stereo':>9} {'d415':>9} {'diff':>7}")
    for d in sorted(stereo):
        for key in statistics + ["correlation 4px"]:
            s = stereo[d]["correlation"]["4px"] if key.startswith("corr") else stereo[d][key]
            p = d415[d]["correlation"]["4px"] if key.startswith("corr") else d415[d][key]
            rel = (p - s) / s if s else float("inf")
            worst = max(worst, abs(rel)) if key in statistics else worst
            rows.append({"statistic": key, "distance_mm": d, "stereo": s, "d415": p, "relative": rel})
            print(f"{key:<20} {d:>8.0f} {s:>9.4f} {p:>9.4f} {100 * rel:>6.1f}%")
    verdict = worst <= args.tolerance
    print(f"largest difference {100 * worst:.1f} % (tolerance {100 * args.tolerance:.0f} %): "
          f"{'within' if verdict else 'OUT OF TOLERANCE'}")
    with open(os.path.join(args.out, "fitted_noise.yaml"), "w") as f:
        f.write("# camera.noise fitted to the stereo model by scripts/fit_depth_model.py\n")
        f.write(f"# scene {args.scene}, seeds {args.seeds}, distances {args.distances_mm} mm\n")
        f.write("camera:\n  noise:\n")
        for key in FITTED:
            f.write(f"    {key}: {settings[key]}\n")
    with open(os.path.join(args.out, "fit.json"), "w") as f:
        json.dump({"scene": args.scene, "seeds": args.seeds, "settings": settings, "rows": rows,
                   "largest_relative_difference": worst, "within_tolerance": verdict}, f, indent=2)
    print(f"wrote {args.out}/fitted_noise.yaml and fit.json")
    return 0 if verdict else 1


if __name__ == "__main__":
    sys.exit(main())
