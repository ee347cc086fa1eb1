"""Place rollouts in a hand-made place scene with a given held grasp (the oracle's
check is the generator's, tested in tests/oracles): the held object is in the hand
at every start and never an obstacle in the observation, the starts keep the
margin with it, the record keeps the grasp and a stored rollout replays; a place
run refuses a skill or start domain of the other task in one line."""

import numpy as np
import pytest
from w2s_test_geometry import held_env_distance
from w2s_test_place import held_box, place_scene, tiny_place_skill

from w2s_drake.affordance import rollouts
from w2s_drake.affordance.rollouts import (
    LOOKING_AWAY,
    RolloutSceneSpec,
    attachment,
    episode_runner,
    replay_rollout,
    run_rollout_scene,
)
from w2s_drake.cli.main import main
from w2s_drake.datasets.rollout_dataset import read_scene, write_scene
from w2s_drake.oracles.episode_setup import oracle_diff_ik
from w2s_drake.robot import panda
from w2s_drake.skills.skill_execution import ExecutionConfig
from w2s_drake.skills.start_sampler import StartDomain


@pytest.fixture(scope="module")
def place_skill(tmp_path_factory):
    return tiny_place_skill(tmp_path_factory.mktemp("place_skill"))


def _X_EO_at_start(runner, q):
    """The held object's pose in the TCP frame in a run's context at t = 0."""
    context, _ = runner._start(np.asarray(q, float), 0, None)
    plant = runner.station.plant
    plant_context = plant.GetMyContextFromRoot(context)
    panda_model = runner.station.panda
    tcp = plant.GetFrameByName(panda_model.tcp_frame, panda_model.instance)
    X_WO = plant.get_body(runner.station.scene_bodies.target).EvalPoseInWorld(
        plant_context
    )
    return tcp.CalcPoseInWorld(plant_context).inverse() @ X_WO


def test_every_run_starts_with_the_held_object_in_the_hand(place_skill):
    """One diagram for the scene, the held object re-posed at each start."""
    held = held_box()
    policy = rollouts._skill(str(place_skill), None)
    q_other = panda.Q_HOME + np.array([0.3, -0.2, 0.1, 0.2, -0.1, 0.2, 0.4])
    runner = episode_runner(place_scene(), policy, "place", held, panda.Q_HOME)
    for q in (q_other, panda.Q_HOME):
        X_EO = _X_EO_at_start(runner, q)
        assert X_EO.IsNearlyEqualTo(held.X_EO, 1e-6), q


@pytest.fixture()
def short_place_episodes(monkeypatch):
    """The hand-made scene and grasp instead of generated ones; skills stopped
    after 12 steps."""
    monkeypatch.setattr(
        rollouts,
        "validated_place_scene",
        lambda spec: (place_scene(spec.env_type, spec.seed), held_box()),
    )
    original = rollouts.SkillEpisodeRunner

    def runner(**kw):
        kw["execution"] = ExecutionConfig(task="place", settle_s=0.3, max_steps=12)
        return original(**kw)

    monkeypatch.setattr(rollouts, "SkillEpisodeRunner", runner)


@pytest.mark.slow
def test_a_place_scene_rolls_out_and_a_stored_rollout_replays(
    tmp_path, place_skill, short_place_episodes
):
    spec = RolloutSceneSpec(
        task="place",
        index=2,
        seed=3,
        env_type=1,
        split="test",
        skill=str(place_skill),
        starts=2,
        away=1,
    )
    record = run_rollout_scene(spec)
    record.validate()
    assert record.looking_away.tolist() == [0, 0, 1]
    assert record.failure_reason[2] == LOOKING_AWAY
    assert (record.steps[:2] > 0).all()
    for reason, success in zip(record.failure_reason, record.success, strict=True):
        assert (reason == "") == bool(success)
    # The observation's target is the container; the held object, in the hand at
    # every view, is no obstacle: no observed point lies on its box (1 cm around).
    scene = place_scene(1, 3)
    p_WK = scene.container.X_WO.GetDeterministicValue().translation()
    assert np.linalg.norm(record.target_W.mean(axis=0)[:2] - p_WK[:2]) < 0.1
    for q_view in record.q_views:
        X_WO = oracle_diff_ik().tcp_pose(q_view) @ held_box().X_EO
        for cloud in (record.obstacles_W, record.target_W):
            p_O = X_WO.inverse().multiply(cloud.T.astype(float)).T
            assert not (np.abs(p_O) < [0.03, 0.03, 0.05]).all(axis=1).any()
    # Every start keeps the sampler's margin with the held object in the hand
    # (Drake's signed distances, outside the checker).
    held = attachment(scene, held_box())
    for q in record.q[:2]:
        assert held_env_distance(scene, q, held) >= 0.015
    # The record keeps the grasp; a stored rollout replays from it alone.
    assert np.allclose(record.held["X_EO"], held_box().X_EO.GetAsMatrix4())
    write_scene(tmp_path / "s.npz", record)
    stored = read_scene(tmp_path / "s.npz")
    assert stored.held == record.held
    np.testing.assert_allclose(stored.held_points_O, held_box().points_O)
    again = replay_rollout(stored, 1)
    assert again.num_steps == stored.steps[1]
    assert again.failure_reason == stored.failure_reason[1]
    # The log's first step comes after the 0.3 s settle, in which the arm holding
    # the object sags (measured: 5e-4 rad).
    np.testing.assert_allclose(again.q[0], stored.q[1], atol=3e-3)
    X_WE = oracle_diff_ik().tcp_pose(stored.q[1])
    assert np.linalg.norm(again.X_WE[0][:3, 3] - X_WE.translation()) < 0.02


def test_place_rollouts_refuse_a_start_domain_of_the_other_task(
    tmp_path, place_skill, capsys
):
    skill = tmp_path / "mixed"
    skill.mkdir()
    for f in place_skill.iterdir():
        if f.is_file():
            (skill / f.name).write_bytes(f.read_bytes())
    StartDomain(task="grasp", distance_m=[0.15, 0.3], view_angle_rad=0.25).save(
        skill / "start_domain.json"
    )
    args = ["rollouts", "--task", "place", "--skill", str(skill), "--scenes", "1"]
    assert main([*args, "--out", str(tmp_path / "ro")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "start_domain.json is for grasp, not place" in err
    assert not (tmp_path / "ro").exists()
