#!/usr/bin/python3
"""Render a scene, perceive its parts and score the poses, all in one Python process.

    PYTHONPATH=build/python /usr/bin/python3 examples/render_perceive_eval.py \
        [--scene scenes/default.yaml] [--set KEY=VALUE ...] [--gl auto|egl|osmesa] [--out DIR]

--out writes the frame (rgb.png, depth.png, mask.png, camera.json, gt.json, tray.json) and
poses.json there, as `traytwin render` and `traytwin perceive` would.
"""

import argparse
import os
import sys
import time

import numpy as np

import traytwin


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="scenes/default.yaml")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--gl", default="auto")
    parser.add_argument("--out")
    args = parser.parse_args()

    try:
        scene = traytwin.Scene.load(args.scene, args.set)
    except traytwin.InputError as e:
        sys.exit(f"error: {e}")
    t0 = time.perf_counter()
    shot = traytwin.render(scene, gl=args.gl)
    t1 = time.perf_counter()
    result = traytwin.perceive(scene, shot)
    t2 = time.perf_counter()
    score = traytwin.evaluate(result, shot.truth, frame=shot.frame)
    t3 = time.perf_counter()

    cam = shot.camera
    print(f"{cam.width}x{cam.height} frame via {shot.gl['context']}; "
          f"depth {np.nanmin(shot.depth):.3f}-{np.nanmax(shot.depth):.3f} m, "
          f"{np.isnan(shot.depth).mean() * 100:.1f} % without depth")
    posed = [p for p in result.parts if p.ok]
    print(f"{len(posed)} of {len(shot.truth.parts)} parts posed ({result.detector} detector)")
    for p in result.parts:
        if p.found and not p.ok:
            print(f"  [{p.hole[0]}, {p.hole[1]}] {p.status}: {p.reason}")
    if posed:
        p = posed[0]
        print(f"  e.g. [{p.hole[0]}, {p.hole[1]}]: t = {np.round(p.t * 1e3, 2)} mm, "
              f"tilt {np.degrees(p.tilt):.2f} deg, grasp yaw {np.degrees(p.yaw):.1f} deg")
    g = score["grasp_error_mm"]
    print(f"grasp error median {g['median']:.2f} mm, p95 {g['p95']:.2f} mm; "
          f"axis error median {score['axis_error_deg']['median']:.2f} deg")
    print(f"MSPD median {score['mspd_px']['median']:.2f} px, "
          f"VSD median {score['vsd']['mean_error']['median']:.3f}, AR_VSD {score['bop_vsd_recall']:.3f}")
    print(f"render {t1 - t0:.2f} s, perceive {t2 - t1:.2f} s, evaluate {t3 - t2:.2f} s")
    if args.out:
        shot.frame.write(args.out)
        shot.truth.write(os.path.join(args.out, "gt.json"))
        shot.tray.write(os.path.join(args.out, "tray.json"))
        result.write(os.path.join(args.out, "poses.json"))
        print(f"wrote {args.out}/")


if __name__ == "__main__":
    main()
