#!/usr/bin/python3
"""Scores a frame's poses with the BOP toolkit's own code and compares with `traytwin eval`.

    scripts/bop_toolkit_check.py --toolkit BOP_TOOLKIT_CHECKOUT --bop BOP_EXPORT --frame FRAME

BOP_EXPORT: a `traytwin dataset --format bop` export of the frame's scene (its model PLY and
models_info.json); FRAME: a frame directory holding gt.json, camera.json, poses.json and the
eval.json `traytwin eval` wrote. The toolkit's inout.load_ply and load_json read the model,
misc.get_symmetry_transformations samples its symmetry (max_sym_disc_step 0.01, as BOP19), and
pose_error.mssd and mspd score every posed part in millimetres and pixels; the script prints how
far traytwin's values are from those (traytwin samples the part's surface, the toolkit uses the
PLY's vertices). Needs python3-numpy and python3-scipy; the toolkit's inout also imports imageio
and png at the top, which the loaders used here never call, so empty modules stand in for them
when they are not installed.
"""
import argparse
import importlib.util
import json
import sys
import types

import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--toolkit", required=True, help="a checkout of thodan/bop_toolkit")
    ap.add_argument("--bop", required=True, help="traytwin dataset --format bop export")
    ap.add_argument("--frame", required=True, help="frame with gt.json, poses.json, eval.json")
    args = ap.parse_args()
    for package, names in (("imageio", ("imageio", "imageio.v2")), ("png", ("png",))):
        if importlib.util.find_spec(package) is None:
            sys.modules.update({n: types.ModuleType(n) for n in names})
    sys.path.insert(0, args.toolkit)
    from bop_toolkit_lib import inout, misc, pose_error

    model = inout.load_ply(args.bop + "/models/obj_000001.ply")
    info = inout.load_json(args.bop + "/models/models_info.json", keys_to_int=True)[1]
    syms = misc.get_symmetry_transformations(info, 0.01)
    with open(args.frame + "/gt.json") as f:
        gt = json.load(f)
    with open(args.frame + "/poses.json") as f:
        poses = json.load(f)
    with open(args.frame + "/eval.json") as f:
        ours = {tuple(p["hole"]): p for p in json.load(f)["parts"]}
    with open(args.frame + "/camera.json") as f:
        cam = json.load(f)
    K = np.array([[cam["fx"], 0, cam["cx"]], [0, cam["fy"], cam["cy"]], [0, 0, 1]])
    X_CW = np.linalg.inv(np.array(gt["X_WC"]))
    truth = {tuple(p["hole"]): np.array(p["X_WP"]) for p in gt["parts"]}
    d_mssd, d_mspd = [], []
    for p in poses["parts"]:
        hole = tuple(p["hole"])
        if p["status"] != "ok" or hole not in truth:
            continue
        est, tru = X_CW @ np.array(p["X_WP"]), X_CW @ truth[hole]
        # BOP's models and translations are in millimetres
        pose = (est[:3, :3], 1e3 * est[:3, 3:], tru[:3, :3], 1e3 * tru[:3, 3:])
        mssd = pose_error.mssd(*pose, model["pts"], syms)
        mspd = pose_error.mspd(*pose, K, model["pts"], syms)
        d_mssd.append(abs(mssd - ours[hole]["mssd_mm"]))
        d_mspd.append(abs(mspd - ours[hole]["mspd_px"]))
    if not d_mssd:
        sys.exit("no posed part with a true part in " + args.frame)
    print("%d parts, %d symmetries; traytwin eval against bop_toolkit: MSSD median %.4f mm, max "
          "%.4f mm; MSPD median %.4f px, max %.4f px" % (len(d_mssd), len(syms),
                                                         np.median(d_mssd), max(d_mssd),
                                                         np.median(d_mspd), max(d_mspd)))


if __name__ == "__main__":
    main()
