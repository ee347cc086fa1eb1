"""scripts/tools/rollout_stats.py: a rollout dataset's success by env type, distance
and view angle, the camera-away negatives left out."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

from w2s_test_episodes import synthetic_scene_rollouts

from w2s_drake.datasets.rollout_dataset import RolloutDataset, RolloutWriter

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "tools" / "rollout_stats.py"
spec = importlib.util.spec_from_file_location("rollout_stats", SCRIPT)
rollout_stats = importlib.util.module_from_spec(spec)
spec.loader.exec_module(rollout_stats)


def _dataset(root: Path, scenes=(0, 1, 6)) -> RolloutDataset:
    with RolloutWriter(root, task="grasp", config={}) as w:
        for i in scenes:
            w.add(synthetic_scene_rollouts(i))
    return RolloutDataset(root)


def test_rates_count_simulated_rollouts_only(tmp_path):
    # Each synthetic scene: 3 simulated starts (1 success, 1 collision, 1 dropped)
    # and 1 camera-away negative; scenes 0 and 6 are env type 1, scene 1 type 2.
    stats = rollout_stats.rollout_stats(_dataset(tmp_path / "r"))
    assert stats["rollouts"] == 9 and stats["successes"] == 3
    env = {row["bin"]: row for row in stats["by_env_type"]}
    assert env[1]["rollouts"] == 6 and env[1]["successes"] == 2
    assert env[1]["failure_reasons"] == {"collision": 2, "dropped": 2}
    assert env[2]["success_rate"] == 1 / 3
    for key in ("by_distance_m", "by_view_angle_rad"):
        assert sum(r["rollouts"] for r in stats[key]) == 9
        assert sum(r["successes"] for r in stats[key]) == 3


def test_the_script_writes_the_figure_and_refuses_an_empty_dataset(tmp_path):
    _dataset(tmp_path / "r")
    out = subprocess.run(
        [
            sys.executable,
            str(SCRIPT),
            "--data",
            str(tmp_path / "r"),
            "--out",
            str(tmp_path / "s.png"),
            "--json-out",
            str(tmp_path / "s.json"),
        ],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "s.png").stat().st_size > 1000
    assert json.loads((tmp_path / "s.json").read_text())["rollouts"] == 9
    _dataset(tmp_path / "empty", scenes=())
    out = subprocess.run(
        [sys.executable, str(SCRIPT), "--data", str(tmp_path / "empty")],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2 and "no simulated rollout" in out.stderr
