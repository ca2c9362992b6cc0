"""traytwin.Camera, Frame, TrayPrior and GroundTruth: frames read from disk or built from NumPy
arrays, with the depth conventions of the frame format (0 in depth.png: no depth, NaN in
metres)."""

import numpy as np
import pytest

import traytwin
from conftest import FIXTURE


def test_fixture_frame_arrays_follow_the_frame_format(fixture_frame):
    frame, _, _ = fixture_frame
    cam = frame.camera
    assert frame.rgb.shape == (cam.height, cam.width, 3) and frame.rgb.dtype == np.uint8
    assert frame.depth.shape == (cam.height, cam.width) and frame.depth.dtype == np.float32
    raw = frame.depth_raw
    assert raw.dtype == np.uint16
    assert np.array_equal(np.isnan(frame.depth), raw == 0)
    valid = raw > 0
    np.testing.assert_allclose(frame.depth[valid], raw[valid] * cam.depth_scale, rtol=1e-6)
    # the tray 1 m below the camera: most of the image lies between 0.5 m and 1.5 m
    assert 0.5 < np.nanmedian(frame.depth) < 1.5
    assert frame.mask.dtype == np.uint16 and frame.mask.max() > 0


def test_camera_matrices(fixture_frame):
    cam = fixture_frame[0].camera
    np.testing.assert_array_equal(cam.K, [[cam.fx, 0, cam.cx], [0, cam.fy, cam.cy], [0, 0, 1]])
    R = cam.X_WC[:3, :3]
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-9)
    assert cam.to_dict()["width"] == cam.width


def test_frame_from_arrays_round_trips_through_disk(fixture_frame, tmp_path):
    frame, _, _ = fixture_frame
    cam = frame.camera
    again = traytwin.Frame(frame.rgb, frame.depth, cam, frame.mask)
    # metres back to the same 16-bit units, NaN back to 0
    assert np.array_equal(again.depth_raw, frame.depth_raw)
    assert np.array_equal(traytwin.Frame(frame.rgb, frame.depth_raw, cam).depth_raw, frame.depth_raw)
    again.write(str(tmp_path))
    read = traytwin.read_frame(str(tmp_path))
    assert np.array_equal(read.rgb, frame.rgb)
    assert np.array_equal(read.depth_raw, frame.depth_raw)
    assert np.array_equal(read.mask, frame.mask)
    np.testing.assert_allclose(read.camera.X_WC, cam.X_WC, atol=1e-12)


def test_frame_without_mask_has_none(fixture_frame):
    frame, _, _ = fixture_frame
    assert traytwin.Frame(frame.rgb, frame.depth, frame.camera).mask is None


def test_arrays_of_the_wrong_shape_or_type_are_refused(fixture_frame):
    frame, _, _ = fixture_frame
    cam = frame.camera
    with pytest.raises(traytwin.InputError, match="the camera's image is") as e:
        traytwin.Frame(frame.rgb, frame.depth[:-1], cam)
    assert e.value.key == "depth"
    with pytest.raises(traytwin.InputError, match="uint8") as e:
        traytwin.Frame(frame.rgb.astype(np.float32), frame.depth, cam)
    assert e.value.key == "rgb"
    with pytest.raises(traytwin.InputError, match="H x W x 3"):
        traytwin.Frame(frame.rgb[:, :, 0], frame.depth, cam)
    with pytest.raises(traytwin.InputError, match="uint16") as e:
        traytwin.Frame(frame.rgb, frame.depth, cam, frame.mask.astype(np.int32))
    assert e.value.key == "mask"
    # 1 mm units hold at most 65.535 m
    far = frame.depth.copy()
    far[3, 5] = 70.0
    with pytest.raises(traytwin.InputError, match=r"pixel \(5, 3\)"):
        traytwin.Frame(frame.rgb, far, cam)


def test_camera_is_checked_as_camera_json_is():
    traytwin.Camera(640, 480, 600, 600, 320, 240)
    with pytest.raises(traytwin.InputError, match="fx") as e:
        traytwin.Camera(640, 480, 0, 600, 320, 240)
    assert e.value.file == "Camera"
    skew = np.eye(4)
    skew[0, 1] = 0.5
    with pytest.raises(traytwin.InputError, match="X_WC"):
        traytwin.Camera(640, 480, 600, 600, 320, 240, X_WC=skew)


def test_tray_prior_and_ground_truth(fixture_frame, tmp_path):
    _, tray, truth = fixture_frame
    assert (tray.rows, tray.cols) == (8, 8)
    holes = tray.holes
    assert len(holes) == 64 and holes[9]["hole"] == (1, 1)
    # neighbouring holes one pitch apart
    step = np.linalg.norm(holes[1]["p_W"] - holes[0]["p_W"])
    assert step == pytest.approx(tray.pitch, abs=1e-9)
    parts = truth.parts
    assert len(parts) > 0 and truth.seed == 1
    assert set(parts[0]) >= {"hole", "X_WP", "tilt_deg", "mask_id", "in_hole"}
    truth.write(str(tmp_path / "gt.json"))
    again = traytwin.read_ground_truth(str(tmp_path / "gt.json"), tray)
    assert again.to_dict() == truth.to_dict()


def test_missing_files_name_the_file(tmp_path):
    with pytest.raises(traytwin.InputError, match="camera.json: cannot open"):
        traytwin.read_frame(str(tmp_path))
    with pytest.raises(traytwin.InputError, match="tray.json"):
        traytwin.read_tray(str(tmp_path / "tray.json"))
    with pytest.raises(traytwin.InputError, match="X_WC"):
        (tmp_path / "camera.json").write_text('{"width": 4, "height": 4, "fx": 5, "fy": 5, '
                                              '"cx": 2, "cy": 2, "depth_scale": 0.001}')
        traytwin.read_camera(str(tmp_path / "camera.json"))


def test_tray_prior_round_trips_through_disk(fixture_frame, tmp_path):
    _, tray, _ = fixture_frame
    tray.write(str(tmp_path / "tray.json"))
    again = traytwin.read_tray(str(tmp_path / "tray.json"))
    assert (again.rows, again.cols, again.pitch) == (tray.rows, tray.cols, tray.pitch)
    np.testing.assert_allclose(again.X_WT, tray.X_WT, atol=1e-12)
    assert again.hole_diameter == tray.hole_diameter and again.hole_depth == tray.hole_depth


def test_failed_writes_raise_io_error_with_the_path(fixture_frame, tmp_path):
    frame, tray, _ = fixture_frame
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(traytwin.IoError, match="cannot create the directory") as e:
        frame.write(str(blocker / "frame"))
    assert isinstance(e.value, OSError) and e.value.path == str(blocker / "frame")
    with pytest.raises(traytwin.IoError):
        tray.write(str(blocker / "tray.json"))
