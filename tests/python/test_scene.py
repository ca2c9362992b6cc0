"""traytwin.Scene: loading, overrides, checks and YAML round trips, with the library's errors."""

import pytest

import traytwin
from conftest import DEFAULT_SCENE


def test_yaml_round_trip_gives_the_same_scene(scene):
    again = traytwin.Scene.from_yaml(scene.yaml(), "again.yaml")
    assert again.yaml() == scene.yaml()
    assert again.seed == scene.seed == 1


def test_save_then_load_gives_the_same_scene(scene, tmp_path):
    path = tmp_path / "saved.yaml"
    scene.save(str(path))
    assert traytwin.Scene.load(str(path)).yaml() == scene.yaml()


def test_overrides_as_list_or_dict_change_the_key(scene):
    as_list = traytwin.Scene.load(DEFAULT_SCENE, ["tray.rows=4", "seed=7"])
    as_dict = traytwin.Scene.load(DEFAULT_SCENE, {"tray.rows": 4, "seed": 7})
    assert repr(as_list) == repr(as_dict) == "<traytwin.Scene 4x8 tray, seed 7>"
    assert as_list.yaml() == as_dict.yaml()
    assert scene.with_overrides({"tray.rows": 4, "seed": 7}).yaml() == as_list.yaml()
    assert repr(scene) == "<traytwin.Scene 8x8 tray, seed 1>"  # the original is unchanged


def test_unknown_key_names_it():
    with pytest.raises(traytwin.InputError, match="is not a scene key") as e:
        traytwin.Scene.load(DEFAULT_SCENE, {"tray.holes": 3})
    assert e.value.key == "tray.holes"
    assert isinstance(e.value, ValueError)


def test_out_of_range_value_names_key_and_range():
    with pytest.raises(traytwin.InputError, match=r"tray\.rows.*allowed") as e:
        traytwin.Scene.load(DEFAULT_SCENE, ["tray.rows=0"])
    assert e.value.key == "tray.rows"


def test_item_without_equals_sign_is_refused():
    with pytest.raises(traytwin.InputError, match="is not KEY=VALUE"):
        traytwin.Scene.load(DEFAULT_SCENE, ["tray.rows"])
    with pytest.raises(traytwin.InputError, match="not one string"):
        traytwin.Scene.load(DEFAULT_SCENE, "tray.rows=4")


def test_file_error_names_file_and_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("seed: 2\ntray:\n  rows: 8\n  colour: red\n")
    with pytest.raises(traytwin.InputError) as e:
        traytwin.Scene.load(str(path))
    assert e.value.file == str(path)
    assert e.value.line == 4
    assert "colour" in str(e.value)


def test_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(traytwin.InputError, match="nothing.yaml"):
        traytwin.Scene.load(str(tmp_path / "nothing.yaml"))


def test_defaults_are_valid_and_seed_is_checked():
    s = traytwin.Scene()
    s.validate()
    s.seed = 42
    assert s.seed == 42
    with pytest.raises(traytwin.InputError, match="out of range"):
        s.seed = -1


def test_scene_keys_are_the_overridable_keys():
    keys = traytwin.scene_keys()
    assert "tray.hole_diameter_mm" in keys and "camera.noise.dropout" in keys
    assert len(keys) == len(set(keys))


def test_relative_paths_are_found_from_base_dir(scene):
    assert scene.base_dir.endswith("scenes")
    copy = traytwin.Scene.from_yaml(scene.yaml(), "copy.yaml", scene.base_dir)
    assert copy.base_dir == scene.base_dir
    copy.base_dir = "/elsewhere"
    assert copy.base_dir == "/elsewhere"
