import json

import numpy as np
import pytest

from w2s_drake.cli.main import main
from w2s_drake.cli.plan import parse_configuration
from w2s_drake.planning.planner import MalformedQueryError
from w2s_drake.robot.panda import Q_HOME
from w2s_drake.scenes.spec import save_scene


def _vec(q) -> str:
    return ",".join(f"{v:.6f}" for v in q)


@pytest.fixture
def scene_file(tmp_path, wall_scene):
    path = tmp_path / "scene.yaml"
    save_scene(wall_scene(), path)
    return path


def _run(capsys, *args):
    # No wall clock (the iteration cap only), so that a loaded machine cannot
    # fail a query; the flag itself is under test too.
    code = main(["plan", "--time-limit", "inf", *args])
    out = capsys.readouterr().out.strip().splitlines()
    return code, out


def test_plan_json_around_the_wall(capsys, scene_file, q_left, q_right):
    code, out = _run(
        capsys,
        "--scene", str(scene_file), f"--start={_vec(q_left)}",
        f"--goal={_vec(q_right)}", "--json",
    )  # fmt: skip
    assert code == 0
    result = json.loads(out[-1])
    assert result["success"] and result["failure_reason"] == ""
    assert result["num_waypoints"] >= 3 and result["collision_checks"] > 0
    np.testing.assert_allclose(result["path"][0], q_left, atol=1e-6)
    np.testing.assert_allclose(result["path"][-1], q_right, atol=1e-6)
    assert result["planning_time_s"] > 0 and result["duration_s"] > 0


def test_max_iterations_flag_is_the_budget(
    capsys, tmp_path, scene_file, q_left, q_right
):
    # Without a clock the same seed takes the same iterations: a cap of one fewer
    # than the wall query needs fails with planning_failed, the cap itself solves.
    # No hand retreat, which solves this query before any RRT-Connect iteration.
    config = tmp_path / "planner.yaml"
    config.write_text("retreat_distance: 0.0\n")
    args = ["--scene", str(scene_file), "--config", str(config)]
    args += [f"--start={_vec(q_left)}"]
    args += [f"--goal={_vec(q_right)}", "--json", "--no-timing"]
    code, out = _run(capsys, *args, "--max-iterations", "500")
    result = json.loads(out[-1])
    assert code == 0 and result["success"], result["message"]
    needed = result["iterations"]
    assert 2 <= needed <= 500
    code, out = _run(capsys, *args, "--max-iterations", str(needed - 1))
    result = json.loads(out[-1])
    assert code == 1 and result["failure_reason"] == "planning_failed"
    assert result["iterations"] == needed - 1
    assert f"no path within {needed - 1} iterations" in result["message"]
    code, out = _run(capsys, *args, "--max-iterations", str(needed))
    result = json.loads(out[-1])
    assert code == 0 and result["iterations"] == needed
    # Not a positive integer: one line naming the flag, exit 2.
    for value in ("0", "-3", "1.5", "many"):
        code, out = _run(capsys, *args, "--max-iterations", value)
        result = json.loads(out[-1])
        assert code == 2 and result["failure_reason"] == "malformed_input"
        assert result["message"] == (
            f"--max-iterations: must be a positive integer, got {value!r}"
        )
    code, out = _run(capsys, *args[:-2], "--max-iterations", "0")
    assert code == 2 and out == [
        "w2s plan: error: --max-iterations: must be a positive integer, got '0'"
    ]


def test_plan_human_output(capsys, scene_file, q_left):
    q_goal = q_left + np.array([0.4, -0.2, 0.0, 0.3, 0.0, 0.0, 0.5])
    code, out = _run(
        capsys, "--scene", str(scene_file), f"--start={_vec(q_left)}",
        f"--goal={_vec(q_goal)}",
    )  # fmt: skip
    assert code == 0
    assert out[0] == "success: True"
    assert any(line.startswith("planning time:") for line in out)
    assert any(line.startswith("path length:") for line in out)


def test_invalid_start_is_not_planning_failed(capsys, scene_file, q_left, q_right):
    in_wall = 0.5 * (q_left + q_right)
    code, out = _run(
        capsys, "--scene", str(scene_file), f"--start={_vec(in_wall)}",
        "--goal=home", "--json",
    )  # fmt: skip
    assert code == 1
    result = json.loads(out[-1])
    assert result["failure_reason"] == "invalid_start" and "wall" in result["message"]


def test_out_of_limits_goal(capsys, scene_file):
    q = Q_HOME.copy()
    q[0] = 3.5
    code, out = _run(
        capsys,
        "--scene",
        str(scene_file),
        "--start=home",
        f"--goal={_vec(q)}",
        "--json",
    )
    assert code == 1 and json.loads(out[-1])["failure_reason"] == "goal_out_of_limits"


@pytest.mark.parametrize(
    "goal, match",
    [
        ("0,0,0,-1,0,1", "need 7"),
        ("0,0,0,-1,0,1,2,3", "need 7"),
        ("0,0,0,-1,0,1,nan", "non-finite"),
        ("0,0,0,-1,x,1,0", "entry 5 'x' is not a number"),
    ],
)
def test_malformed_vectors(capsys, scene_file, goal, match):
    code, out = _run(
        capsys, "--scene", str(scene_file), "--start=home", f"--goal={goal}", "--json"
    )
    assert code == 2
    result = json.loads(out[-1])
    assert result["failure_reason"] == "malformed_input" and match in result["message"]


def test_missing_scene_file(capsys, tmp_path):
    code, out = _run(
        capsys, "--scene", str(tmp_path / "nope.yaml"), "--start=home", "--goal=home"
    )
    assert code == 2 and "does not exist" in out[-1]


def test_parse_configuration():
    np.testing.assert_array_equal(parse_configuration("home", "q"), Q_HOME)
    np.testing.assert_allclose(
        parse_configuration(" 1, 2,3,4,5,6,7 ", "q"), np.arange(1.0, 8.0)
    )
    with pytest.raises(MalformedQueryError, match="start"):
        parse_configuration("1,2", "start")


def _goal_near_wall(checker, q_left, distance):
    """q_left with joint 1 bisected so the hand is ``distance`` from the wall."""
    q = q_left.copy()
    lo, hi = 0.0, 0.5
    for _ in range(30):
        q[0] = 0.5 * (lo + hi)
        pairs = checker.colliding_pairs(q)
        lo, hi = (q[0], hi) if pairs and pairs[0][2] < distance else (lo, q[0])
    return q


def test_clearance_and_finger_width_flags(capsys, scene_file, wall_checker, q_left):
    # A goal 4 mm from the wall: refused at the default 1 cm, planned at 2 mm.
    q_goal = _goal_near_wall(wall_checker, q_left, 0.004)
    q_start = q_left + np.array([0.4, -0.2, 0.0, 0.3, 0.0, 0.0, 0.5])
    args = ["--scene", str(scene_file), f"--start={_vec(q_start)}"]
    args += [f"--goal={_vec(q_goal)}", "--json", "--no-timing"]
    code, out = _run(capsys, *args)
    result = json.loads(out[-1])
    assert code == 1 and result["failure_reason"] == "invalid_goal"
    assert "wall 4.0 mm" in result["message"]
    code, out = _run(capsys, *args, "--clearance", "0.002", "--finger-width", "0.02")
    result = json.loads(out[-1])
    assert code == 0 and result["success"], result["message"]
    assert result["clearance_m"] == 0.002 and result["finger_width_m"] == 0.02
    # Bad values: one line naming the setting, exit 2.
    for flag, value in (("--finger-width", "0.2"), ("--clearance", "-0.01")):
        code, out = _run(capsys, *args, flag, value)
        result = json.loads(out[-1])
        assert code == 2 and result["failure_reason"] == "malformed_input"
        assert f"PlannerConfig.{flag[2:].replace('-', '_')}" in result["message"]


def test_scene_without_table_or_target(capsys, tmp_path):
    # A planning-only scene from another tool: no table, no target, one board.
    board = (
        "structure:\n"
        "- name: board\n"
        "  shape: !Box {size: [0.3, 0.3, 0.02]}\n"
        "  X_WO: {translation: [0.4, 0.5, 0.3]}\n"
        "  fixed: true\n"
    )
    q_low = np.array([0.0, 1.0, 0.0, -1.6, 0.0, 2.5, 0.8])  # TCP 7 cm below z = 0.
    results = {}
    for table in ("null", "{size: [1.4, 1.6, 0.05], center_xy: [0.45, 0.0]}"):
        path = tmp_path / "obstacles.yaml"
        path.write_text(f"table: {table}\ntarget: null\n" + board)
        code, out = _run(
            capsys, "--scene", str(path), "--start=home", f"--goal={_vec(q_low)}",
            "--json", "--no-timing",
        )  # fmt: skip
        results[table] = (code, json.loads(out[-1]))
    code, result = results["null"]
    assert code == 0 and result["success"], result["message"]
    code, result = next(r for t, r in results.items() if t != "null")
    assert result["failure_reason"] == "invalid_goal" and "table" in result["message"]
