"""Shared fixtures of the Python module's tests: the source tree, the traytwin tool the
results are compared with, the committed fixture frame and one rendered frame of the default
scene (rendering follows TRAYTWIN_GL, as the C++ render tests do)."""

import os
import pathlib
import subprocess

import pytest

import traytwin

SOURCE = pathlib.Path(os.environ.get("TRAYTWIN_SOURCE_DIR",
                                     pathlib.Path(__file__).resolve().parents[2]))
DEFAULT_SCENE = str(SOURCE / "scenes" / "default.yaml")
FIXTURE = str(SOURCE / "tests" / "fixtures" / "default_seed1")


def run_cli(*args):
    """Runs the traytwin tool (TRAYTWIN_BINARY, else build/apps/traytwin) and returns its
    output; a failure fails the test with what it printed."""
    binary = os.environ.get("TRAYTWIN_BINARY", str(SOURCE / "build" / "apps" / "traytwin"))
    done = subprocess.run([binary, *args], capture_output=True, text=True)
    assert done.returncode == 0, f"traytwin {' '.join(args)}:\n{done.stdout}{done.stderr}"
    return done.stdout


@pytest.fixture(scope="session")
def scene():
    return traytwin.Scene.load(DEFAULT_SCENE)


@pytest.fixture(scope="session")
def capture(scene):
    return traytwin.render(scene)


@pytest.fixture(scope="session")
def fixture_frame():
    return (traytwin.read_frame(FIXTURE), traytwin.read_tray(FIXTURE + "/tray.json"),
            traytwin.read_ground_truth(FIXTURE + "/gt.json"))
