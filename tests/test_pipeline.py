"""The deployed pipeline: each stage's failure is a reason in the result, and a
naive and an optimised start each run end to end (reach, then the skill)."""

import math
from pathlib import Path

import numpy as np
import pytest
import torch
from w2s_test_affordance import SMALL, obj
from w2s_test_geometry import robot_env_distance

from w2s_drake.affordance.affordance_model import AffordanceModel
from w2s_drake.affordance.network import AffordanceNetwork
from w2s_drake.optimisation.start_configuration import StartOptimiserConfig
from w2s_drake.pipeline import PipelineConfig, run_pipeline_episode
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.scenes import spec as sp


def clock_free_planner() -> PlannerConfig:
    """The tests' reach budget: RRT-Connect iterations and no wall clock, so that a
    loaded machine cannot fail the reach (the default 1 s of wall time is some
    100-150 iterations on an idle machine here, docs/planning.md)."""
    return PlannerConfig(time_limit=math.inf, max_iterations=500)


def clutter(target_xyz=(0.55, 0.0, 0.03), structure=()):
    return sp.SceneSpec(
        env_type=2,
        task="grasp",
        target=obj("target", sp.Box(size=[0.05, 0.05, 0.06]), target_xyz, source="box"),
        obstacles=[
            obj("can", sp.Cylinder(radius=0.04, length=0.15), [0.5, 0.18, 0.075]),
            obj("block", sp.Box(size=[0.06, 0.06, 0.2]), [0.62, -0.15, 0.1]),
        ],
        structure=list(structure),
    )


@pytest.fixture(scope="module")
def model():
    torch.manual_seed(0)
    return AffordanceModel(network=AffordanceNetwork(SMALL))


def test_a_hidden_target_fails_at_observe_with_the_reason():
    walls = [
        obj(f"wall{i}", sp.Box(size=size), p, fixed=True)
        for i, (size, p) in enumerate(
            [
                ([0.3, 0.3, 0.02], [0.55, 0.0, 0.2]),
                ([0.02, 0.3, 0.19], [0.41, 0.0, 0.095]),
                ([0.02, 0.3, 0.19], [0.69, 0.0, 0.095]),
                ([0.26, 0.02, 0.19], [0.55, 0.14, 0.095]),
                ([0.26, 0.02, 0.19], [0.55, -0.14, 0.095]),
            ]
        )
    ]
    scene = sp.SceneSpec(
        env_type=6,
        task="grasp",
        target=obj("target", sp.Box(size=[0.05, 0.05, 0.06]), [0.55, 0.0, 0.03]),
        structure=walls,
    )
    result = run_pipeline_episode(scene=scene, config=PipelineConfig(chooser="naive"))
    assert not result.success and result.stage == "observe"
    assert "no observation view saw the target" in result.failure_reason
    assert result.q_start is None and "observe" in result.wall_s


def test_no_start_fails_at_choose_with_the_sampler_report():
    config = PipelineConfig(chooser="naive")
    # More target pixels than the 160 x 120 wrist image has: no start passes.
    config.sampler.min_target_pixels = 20_000
    config.sampler.max_tries_per_start = 5
    result = run_pipeline_episode(scene=clutter(), config=config)
    assert result.stage == "choose" and not result.success
    assert "no start" in result.failure_reason
    assert "target occluded or too small" in result.failure_reason


@pytest.mark.slow
@pytest.mark.parametrize("chooser", ["naive", "affordance"])
def test_an_episode_runs_end_to_end_from_a_chosen_start(chooser, model):
    scene = clutter()
    config = PipelineConfig(
        chooser=chooser,
        optimiser=StartOptimiserConfig(max_iterations=20),
        planner=clock_free_planner(),
    )
    result = run_pipeline_episode(scene=scene, config=config, seed=0, model=model)
    assert result.stage in ("", "skill"), result.failure_reason
    q = np.array(result.q_start)
    # The start keeps the sampler's margin from the true scene (perceived geometry
    # planned it), and the reach came first.
    assert robot_env_distance(scene, q) >= 0.01
    assert result.handover_s > 0 and result.sim_s > result.handover_s
    assert result.steps > 0 and result.plan["success"]
    assert result.plan["iterations"] <= 500
    assert set(result.wall_s) >= {"observe", "know", "choose", "reach", "skill"}
    if chooser == "affordance":
        assert result.optimiser["cost_evaluations"] > 0
        assert np.isfinite(result.logit) and 0 < result.score < 1
        # The scorer in the diagram scored the start the arm actually reached.
        assert result.reached_score == pytest.approx(result.score, abs=0.05)
    else:
        assert np.isnan(result.score) and result.optimiser is None


@pytest.mark.slow
@pytest.mark.parametrize("env_type", [1, 2, 3, 4, 5, 6])
def test_w2s_run_runs_end_to_end_in_every_env_type(env_type, tmp_path, capsys):
    """`w2s run` with the shipped models: an outcome with a reason, never a
    traceback; the scenario, scene and result travel with the video."""
    import json

    from w2s_drake.cli.main import main

    video = tmp_path / "run.mp4"
    code = main(
        ["run", "--env-type", str(env_type), "--seed", "0", "--video", str(video)]
        + ["--json"]
    )
    assert code in (0, 1)
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["success"] == (code == 0)
    assert result["success"] or (result["stage"] and result["failure_reason"])
    for suffix in (".scenario.yaml", ".scene.yaml", ".result.json"):
        assert video.with_suffix(suffix).is_file()
    assert video.is_file() == (result["q_start"] is not None)


def test_w2s_run_refuses_bad_input_in_one_line(tmp_path, capsys):
    from w2s_drake.cli.main import main

    scene = tmp_path / "s.yaml"
    scene.write_text("env_type: 1\n")
    mesh = tmp_path / "m.obj"
    mesh.write_text("v 0 0 0\n")
    cases = [
        (["--video", "x.avi"], "--video must be an .mp4"),
        (["--threads", "-1"], "--threads must be >= 0"),
        (["--method", "best"], "chooser"),
        (["--affordance", str(tmp_path)], "no affordance checkpoint"),
        (
            ["--method", "bc-ee", "--bc-ee", str(tmp_path)],
            "no bc-ee checkpoint at",
        ),
        (["--scene", str(scene), "--target-mesh", str(mesh)], "generated scene only"),
    ]
    for extra, message in cases:
        assert main(["run", *extra]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and message in err, err


def test_start_draws_below_the_starts_is_refused():
    with pytest.raises(ValueError, match=r"start_draws: must be 0 .* >= starts"):
        PipelineConfig(starts=3, start_draws=2)
    assert PipelineConfig(start_draws=12).start_draws == 12
    # The default draws as many as the starts, whatever their number.
    assert PipelineConfig(starts=5).start_draws == 0


def test_perceived_boxes_inside_the_arm_at_its_initial_configuration_are_dropped():
    from w2s_drake.pipeline.pipeline_episode import _clear_of_robot
    from w2s_drake.planning.planner import MakePandaCollisionChecker
    from w2s_drake.planning.planner_config import PlannerConfig
    from w2s_drake.robot import panda

    checker = MakePandaCollisionChecker(scene=None, config=PlannerConfig())
    X_WTcp, _ = checker.tcp_pose_and_jacobian(panda.Q_HOME)
    # 8 cm behind the TCP, back along the approach: inside the hand.
    p_WHand = X_WTcp @ np.array([0.0, 0.0, -0.08])
    at_hand = obj("voxels_1", sp.Box(size=[0.04] * 3), p_WHand, fixed=True)
    far = obj("voxels_2", sp.Box(size=[0.03] * 3), [0.6, 0.3, 0.1], fixed=True)
    scene = clutter(structure=[at_hand, far])
    cleared = _clear_of_robot(scene, panda.Q_HOME, PlannerConfig())
    assert [o.name for o in cleared.structure] == ["voxels_2"]
    assert cleared.obstacles == scene.obstacles and cleared.target == scene.target


@pytest.mark.slow
def test_the_cvae_chooser_hands_a_checked_start_to_the_planner():
    """The generative baseline with the shipped CVAE: its start keeps the sampler's
    margin from the true scene and carries its negative ELBO; a scene where none of
    its samples passes the checks says so at choose."""
    scene = clutter()
    config = PipelineConfig(chooser="cvae", planner=clock_free_planner())
    result = run_pipeline_episode(scene=scene, config=config, seed=0)
    assert result.stage not in ("observe", "know"), result.failure_reason
    assert "CVAE starts kept" in result.sampling or "no CVAE start" in (
        result.failure_reason
    )
    if result.stage != "choose":
        q = np.array(result.q_start)
        assert robot_env_distance(scene, q) >= 0.01
        assert np.isfinite(result.nelbo) and np.isnan(result.score)
        assert result.optimiser is None and result.plan["success"]


def test_the_shipped_models_are_found_from_any_working_directory(tmp_path, monkeypatch):
    from w2s_drake import MODELS_DIR, shipped_path

    monkeypatch.chdir(tmp_path)
    config = PipelineConfig().with_shipped_paths()
    assert Path(config.skill) == MODELS_DIR / "skills" / "grasp_cpu"
    assert (Path(config.affordance) / "config.yaml").is_file()
    # A path that exists where it is given wins; one that exists nowhere stays.
    (tmp_path / "models" / "skills" / "grasp_cpu").mkdir(parents=True)
    assert shipped_path("models/skills/grasp_cpu") == "models/skills/grasp_cpu"
    assert shipped_path("no/such/model") == "no/such/model"
