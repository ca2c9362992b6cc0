"""traytwin.run_tray and traytwin.read_campaign: one tray end to end as `traytwin run`, and a
campaign's results as dictionaries."""

import json

import pytest

import traytwin
from conftest import DEFAULT_SCENE, run_cli


def outcome(results):
    """What a run concluded, without wall-clock times."""
    summary = {k: v for k, v in results["summary"].items()
               if k not in ("wall_time_s", "perception_time_s")}
    return {"summary": summary,
            "parts": [(p["hole"], p["success"], p["reason"]) for p in results["parts"]]}


def test_run_tray_is_traytwin_run(scene, capture, tmp_path):
    results = traytwin.run_tray(scene, scorer="geometric", gl=capture.gl["backend"])
    run_cli("run", "--scene", DEFAULT_SCENE, "--scorer", "geometric", "--no-video",
            "--out", str(tmp_path), "--gl", capture.gl["backend"])
    cli = json.loads((tmp_path / "results.json").read_text())
    assert outcome(results) == outcome(cli)
    summary = results["summary"]
    # the default cell picks every part (README, quick start)
    assert summary["succeeded"] == summary["parts"] > 0


def test_run_tray_checks_its_arguments(scene):
    with pytest.raises(traytwin.InputError, match="scorer"):
        traytwin.run_tray(scene, scorer="dice")
    with pytest.raises(traytwin.InputError, match="max_picks"):
        traytwin.run_tray(scene, max_picks=-2)


def test_read_campaign_gives_every_configuration(capture, tmp_path):
    out = tmp_path / "stress"
    run_cli("stress", "--scene", DEFAULT_SCENE, "--configs", "2", "--out", str(out),
            "--gl", capture.gl["backend"])
    campaign = traytwin.read_campaign(str(out))
    assert campaign["campaign"]["kind"] == "stress"
    records = campaign["records"]
    assert [r["config"] for r in records] == [0, 1]
    lines = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert sorted(records, key=lambda r: r["config"]) == sorted(lines, key=lambda r: r["config"])
    assert campaign["warnings"] == [] and campaign["doubled"] == []


def test_read_campaign_names_what_is_missing(tmp_path):
    with pytest.raises(traytwin.InputError, match="campaign.json"):
        traytwin.read_campaign(str(tmp_path))
