"""traytwin.render: the settled cell's frame as NumPy arrays, with its camera and ground truth,
the same frame `traytwin render` writes. Rendering follows TRAYTWIN_GL (auto: EGL, else
OSMesa)."""

import json

import numpy as np
import pytest

import traytwin
from conftest import DEFAULT_SCENE, run_cli


def test_arrays_have_the_camera_size_and_types(capture):
    cam = capture.camera
    assert capture.rgb.shape == (cam.height, cam.width, 3) and capture.rgb.dtype == np.uint8
    assert capture.depth.shape == (cam.height, cam.width) and capture.depth.dtype == np.float32
    assert capture.mask.shape == (cam.height, cam.width) and capture.mask.dtype == np.uint16
    assert capture.settle["all_at_rest"] and capture.settle["all_in_hole"]
    assert capture.gl["backend"] in ("egl", "osmesa")
    assert capture.timing_ms["rgb"] > 0


def test_every_visible_part_has_its_mask_and_box(capture):
    mask = capture.mask
    for p in capture.truth.parts:
        pixels = np.argwhere(mask == p["mask_id"])
        if p["visible_fraction"] == 0:
            continue
        assert len(pixels) > 20, p["hole"]
        x0, y0, x1, y1 = p["bbox"]
        assert pixels[:, 1].min() >= x0 and pixels[:, 1].max() <= x1
        assert pixels[:, 0].min() >= y0 and pixels[:, 0].max() <= y1


def test_ideal_depth_meets_the_true_part_tops(scene):
    # ideal depth: the nearest depth on each part is the rim of its top face nearest the camera
    shot = traytwin.render(scene.with_overrides({"camera.depth_model": "ideal"}))
    truth = shot.truth.to_dict()
    X_CW = np.linalg.inv(np.array(truth["X_WC"]))
    radius = 0.005  # scenes/default.yaml: the part is 10 mm across
    depth, mask = shot.depth, shot.mask
    checked = 0
    for p in truth["parts"]:
        on_part = depth[(mask == p["mask_id"]) & ~np.isnan(depth)]
        if len(on_part) < 50:
            continue
        top_C = X_CW @ np.append(p["top_W"], 1.0)
        axis_C = X_CW[:3, :3] @ np.array(p["axis_W"])
        nearest = top_C[2] - radius * np.sqrt(max(0.0, 1 - axis_C[2] ** 2))
        # within 0.75 mm: the pixel nearest the rim lies within a pixel's footprint of it (0.7
        # mm at 1 m), on a face the camera sees at a slant; plus the depth unit (0.1 mm)
        assert abs(on_part.min() - nearest) < 0.75e-3, p["hole"]
        checked += 1
    assert checked >= 40


def test_frame_is_the_one_traytwin_render_writes(capture, tmp_path):
    run_cli("render", "--scene", DEFAULT_SCENE, "--out", str(tmp_path), "--gl", capture.gl["backend"])
    cli = traytwin.read_frame(str(tmp_path))
    assert np.array_equal(cli.rgb, capture.rgb)
    assert np.array_equal(cli.depth_raw, capture.frame.depth_raw)
    assert np.array_equal(cli.mask, capture.mask)
    np.testing.assert_allclose(cli.camera.X_WC, capture.camera.X_WC, atol=1e-12)
    gt = json.loads((tmp_path / "gt.json").read_text())
    assert gt["parts"] == json.loads(json.dumps(capture.truth.to_dict()["parts"]))


def test_without_truth_the_frame_is_the_same(scene, capture):
    bare = traytwin.render(scene, with_truth=False)
    assert np.array_equal(bare.rgb, capture.rgb)
    assert bare.truth.parts == []


def test_a_process_keeps_its_first_backend(scene, capture):
    other = "osmesa" if capture.gl["backend"] == "egl" else "egl"
    with pytest.raises(traytwin.InputError, match="one OpenGL backend") as e:
        traytwin.render(scene, gl=other)
    assert e.value.key == "gl"
    with pytest.raises(traytwin.InputError, match="is not one of"):
        traytwin.render(scene, gl="vulkan")


def test_perceive_on_a_capture(scene, capture):
    result = traytwin.perceive(scene, capture)
    e = traytwin.evaluate(result, capture.truth)
    assert e["parts_posed"] >= e["parts_present"] - 1
    assert e["grasp_error_mm"]["median"] <= 1.0
