"""The scripted grasp demo runs the whole station and writes a video."""

import imageio.v2 as imageio
import numpy as np
import pytest

from w2s_drake.cli.main import main
from w2s_drake.evaluation.station_demo import StationDemoConfig, run_station_demo


def test_scripted_grasp_lifts_the_box_deterministically():
    a = run_station_demo(StationDemoConfig())
    assert a.success and a.lift_m > 0.1
    assert a.target_points_seen_at_start > 30
    b = run_station_demo(StationDemoConfig())
    assert a.lift_m == b.lift_m


@pytest.mark.slow
def test_w2s_demo_writes_an_mp4_that_shows_motion(tmp_path, capsys):
    video = tmp_path / "demo.mp4"
    assert main(["demo", "--scripted", "--video", str(video), "--json"]) == 0
    frames = [f for f in imageio.get_reader(video)]
    assert len(frames) > 150 and frames[0].shape == (480, 640, 3)
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 1.0
    assert '"success": true' in capsys.readouterr().out.splitlines()[-1]
    assert (tmp_path / "demo.config.yaml").is_file()


def test_bad_demo_config_is_rejected():
    with pytest.raises(ValueError, match="too wide"):
        StationDemoConfig(box_size=[0.09, 0.09, 0.1])


def test_the_learnt_demo_names_a_missing_checkpoint(tmp_path, capsys):
    code = main(
        [
            "demo",
            "--grasp-skill",
            str(tmp_path / "none"),
            "--video",
            str(tmp_path / "demo.mp4"),
        ]
    )
    assert code == 2
    assert "no grasp skill checkpoint" in capsys.readouterr().err


@pytest.mark.slow
def test_w2s_demo_runs_the_shipped_skills_and_films_them(tmp_path, capsys):
    import json

    video = tmp_path / "demo.mp4"
    assert main(["demo", "--video", str(video), "--json"]) == 0
    episodes = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert [e["task"] for e in episodes] == ["grasp", "place"]
    assert all(e["steps"] > 0 and e["object_source"] for e in episodes)
    frames = [f for f in imageio.get_reader(video)]
    assert len(frames) > 30 and frames[0].shape == (480, 640, 3)
    assert (tmp_path / "demo.config.yaml").is_file()
