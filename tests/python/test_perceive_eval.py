"""traytwin.perceive and traytwin.evaluate on the committed fixture frame: the poses as Python
objects, the same poses and scores as `traytwin perceive` and `traytwin eval` give."""

import json
import math
import threading

import numpy as np
import pytest

import traytwin
from conftest import DEFAULT_SCENE, FIXTURE, run_cli


@pytest.fixture(scope="module")
def perceived(scene, fixture_frame):
    frame, tray, _ = fixture_frame
    return traytwin.perceive(scene, frame, tray)


def test_poses_are_objects_with_rigid_numpy_poses(perceived, fixture_frame):
    _, tray, truth = fixture_frame
    parts = perceived.parts
    assert len(parts) == tray.rows * tray.cols
    assert perceived.detector == "classical" and perceived.tray_found
    truth_by_hole = {tuple(p["hole"]): p for p in truth.parts}
    posed = [p for p in parts if p.ok]
    assert len(posed) >= 63  # the fixture's accuracy target, of 64 parts
    for p in posed:
        assert p.status == "ok" and p.reason == ""
        np.testing.assert_allclose(p.R @ p.R.T, np.eye(3), atol=1e-9)
        np.testing.assert_allclose(p.X_WP[:3, 3], p.t)
        np.testing.assert_allclose(p.axis_W, p.R[:, 2], atol=1e-9)
        # the jaws close horizontally, across the part (10 mm) within the 17 mm opening
        assert abs(p.closing_W[2]) < 1e-9 and abs(np.linalg.norm(p.closing_W) - 1) < 1e-9
        assert 9e-3 < p.grasp_width < 17e-3
        # fit residuals of the order of the D415 model's depth noise at 1 m (about 1 mm)
        assert 0 < p.rmse < 3e-3 and 0 < p.inlier_fraction <= 1
        # the part's centre within 2 mm of the truth (the grasp targets are 1 mm median)
        true_t = np.array(truth_by_hole[p.hole]["X_WP"])[:3, 3]
        assert np.linalg.norm(p.t - true_t) < 2e-3
    for p in parts:
        if not p.ok:
            assert p.R is None and p.X_WP is None and p.grasp_W is None
    assert perceived.timing_ms["total"] > 0


def test_poses_match_the_command_line(perceived, tmp_path):
    out = tmp_path / "poses.json"
    run_cli("perceive", "--frame", FIXTURE, "--scene", DEFAULT_SCENE, "--out", str(out))
    cli = json.loads(out.read_text())
    ours = perceived.to_dict()
    assert ours["detector"] == cli["detector"]
    assert len(ours["parts"]) == len(cli["parts"])
    for a, b in zip(ours["parts"], cli["parts"]):
        assert (a["hole"], a["status"]) == (b["hole"], b["status"])
        if a["status"] == "ok":
            np.testing.assert_allclose(a["X_WP"], b["X_WP"], atol=1e-12)
            np.testing.assert_allclose(a["grasp_W"], b["grasp_W"], atol=1e-12)


def scores(e):
    """The numbers of an eval.json that do not depend on the run (no timings, no paths)."""
    return {k: v for k, v in e.items() if k not in ("timing_ms", "frame", "poses")}


def test_evaluation_matches_traytwin_eval(perceived, fixture_frame, tmp_path):
    frame, tray, truth = fixture_frame
    poses = tmp_path / "poses.json"
    perceived.write(str(poses))
    run_cli("eval", "--frame", FIXTURE, "--poses", str(poses), "--out", str(tmp_path / "eval.json"))
    cli = json.loads((tmp_path / "eval.json").read_text())
    from_objects = traytwin.evaluate(perceived, truth, frame=frame)
    from_files = traytwin.evaluate(str(poses), FIXTURE + "/gt.json", tray, frame=frame)
    assert cli["mspd_px"]["median"] > 0 and from_objects["mspd_px"] == cli["mspd_px"]
    assert cli["vsd"]["mean_error"]["median"] > 0 and from_objects["vsd"] == cli["vsd"]
    # with the camera alone: MSPD, no VSD
    camera_only = traytwin.evaluate(perceived, truth, camera=frame.camera)
    assert camera_only["mspd_px"] == cli["mspd_px"] and camera_only["vsd"] is None
    assert scores(from_files) == scores(cli)
    # written and read back, the poses lose nothing eval uses
    assert json.dumps(scores(from_objects), sort_keys=True) == json.dumps(scores(cli), sort_keys=True)


def test_evaluation_meets_the_fixture_targets(perceived, fixture_frame):
    e = traytwin.evaluate(perceived, fixture_frame[2])
    assert e["parts_present"] == 64
    assert e["parts_posed"] >= 63 and e["empty_holes_reported_as_parts"] == 0
    assert e["grasp_error_mm"]["median"] <= 1.0
    assert e["grasp_error_mm"]["p95"] <= 3.0
    assert e["axis_error_deg"]["median"] <= 1.5
    assert len(e["parts"]) == 64 and e["detector"] == "classical"


def test_evaluate_refuses_none():
    with pytest.raises(traytwin.InputError, match="poses"):
        traytwin.evaluate(None, FIXTURE + "/gt.json")


def test_oracle_detector_uses_the_truth(scene, fixture_frame):
    frame, tray, truth = fixture_frame
    with pytest.raises(traytwin.InputError, match="oracle"):
        traytwin.perceive(scene, frame, tray, detector="oracle")
    with pytest.raises(traytwin.InputError, match="--detector"):
        traytwin.perceive(scene, frame, tray, detector="psychic")
    oracle = traytwin.perceive(scene, frame, tray, truth, detector="oracle")
    assert oracle.detector == "oracle"
    assert all(p.detected for p in oracle.parts if p.found)


def test_frames_from_arrays_perceive_as_frames_from_disk(scene, fixture_frame, perceived):
    frame, tray, _ = fixture_frame
    # as a real capture arrives: arrays and intrinsics, no mask
    cam = frame.camera
    camera = traytwin.Camera(cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy,
                             cam.depth_scale, cam.X_WC)
    again = traytwin.perceive(scene, traytwin.Frame(frame.rgb, frame.depth, camera), tray)
    for a, b in zip(again.parts, perceived.parts):
        assert a.status == b.status
        if a.ok:
            np.testing.assert_allclose(a.X_WP, b.X_WP, atol=1e-12)


def test_threads_perceive_at_once_with_the_same_results(scene, fixture_frame, perceived):
    frame, tray, _ = fixture_frame
    results = [None, None]

    def work(i):
        results[i] = traytwin.perceive(scene, frame, tray)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        assert [p.status for p in r.parts] == [p.status for p in perceived.parts]
        for a, b in zip(r.parts, perceived.parts):
            if a.ok:
                assert math.isclose(a.yaw, b.yaw, abs_tol=1e-12)


def test_learned_detector_finds_its_model_from_any_directory(scene, fixture_frame, monkeypatch,
                                                             tmp_path):
    frame, tray, truth = fixture_frame
    monkeypatch.chdir(tmp_path)  # assets/models/ is found by its built-in path, not the cwd
    result = traytwin.perceive(scene, frame, tray, detector="onnx")
    assert result.detector == "onnx"
    assert traytwin.evaluate(result, truth)["parts_posed"] >= 63
