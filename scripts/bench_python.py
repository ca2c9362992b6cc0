#!/usr/bin/python3
"""Render + perceive + eval of one scene from Python against the traytwin tool doing the same.

    /usr/bin/python3 scripts/bench_python.py [--reps 5] [--scene scenes/default.yaml]
                                             [--build build] [--gl auto]

Each repetition times, one after the other:
  cli      `traytwin render`, `traytwin perceive` and `traytwin eval`, three processes that pass
           the frame and the poses through files, as a shell script would;
  python   a fresh /usr/bin/python3 process that imports traytwin and calls render, perceive
           and evaluate (the interpreter's start and the import included);
  in-proc  the same three calls in this process, the module imported and the OpenGL context
           made once beforehand.
Prints the median and the range of each, and the ratios of the medians to the CLI's.
"""

import argparse
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
PYTHON = "/usr/bin/python3"
WORK = """
import sys, traytwin
scene = traytwin.Scene.load(sys.argv[1])
shot = traytwin.render(scene, gl=sys.argv[2])
traytwin.evaluate(traytwin.perceive(scene, shot), shot.truth, frame=shot.frame)
"""


def timed(fn):
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def run(cmd, env=None):
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=5)
    parser.add_argument("--scene", default=str(ROOT / "scenes" / "default.yaml"))
    parser.add_argument("--build", default=str(ROOT / "build"))
    parser.add_argument("--gl", default="auto")
    args = parser.parse_args()
    if args.reps < 1:
        sys.exit("error: --reps: must be at least 1")
    tool = os.path.join(args.build, "apps", "traytwin")
    env = dict(os.environ, PYTHONPATH=os.path.join(args.build, "python"))
    sys.path.insert(0, env["PYTHONPATH"])
    import traytwin  # noqa: E402  (from the build given)

    scene = traytwin.Scene.load(args.scene)
    traytwin.render(scene, gl=args.gl, with_truth=False)  # the OpenGL context, made once

    def cli(tmp):
        frame = os.path.join(tmp, "frame")
        run([tool, "render", "--scene", args.scene, "--out", frame, "--gl", args.gl])
        run([tool, "perceive", "--frame", frame, "--scene", args.scene])
        run([tool, "eval", "--frame", frame, "--poses", os.path.join(frame, "poses.json")])

    def in_process():
        shot = traytwin.render(scene, gl=args.gl)
        traytwin.evaluate(traytwin.perceive(scene, shot), shot.truth, frame=shot.frame)

    times = {"cli": [], "python": [], "in-proc": []}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.reps):
            times["cli"].append(timed(lambda: cli(tmp)))
            times["python"].append(
                timed(lambda: run([PYTHON, "-c", WORK, args.scene, args.gl], env)))
            times["in-proc"].append(timed(in_process))

    print(f"render + perceive + eval of {args.scene}, {args.reps} repetitions, wall seconds")
    base = statistics.median(times["cli"])
    for name, t in times.items():
        m = statistics.median(t)
        print(f"  {name:8s} median {m:6.3f}  range {min(t):6.3f}-{max(t):6.3f}  "
              f"ratio to cli {m / base:5.3f}")


if __name__ == "__main__":
    main()
