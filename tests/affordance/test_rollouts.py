"""One scene's rollouts with a real (tiny) skill in a hand-made scene: the record is
consistent, a stored rollout replays exactly, camera-away negatives are flagged."""

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform
from w2s_test_rollouts import tiny_skill

from w2s_drake.affordance import rollouts
from w2s_drake.affordance.rollouts import (
    LOOKING_AWAY,
    RolloutSceneSpec,
    replay_rollout,
    rollout_scene_outcome,
    run_rollout_scene,
)
from w2s_drake.datasets.rollout_dataset import read_scene, write_scene
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.skill_execution import ExecutionConfig


def box_scene(spec) -> sp.SceneSpec:
    def box(name, p, size):
        return sp.SceneObject(
            name=name, shape=sp.Box(size=size), X_WO=Transform(RigidTransform(p))
        )

    return sp.SceneSpec(
        env_type=spec.env_type,
        seed=spec.seed,
        task="grasp",
        target=box("target", [0.55, 0.0, 0.06], [0.05, 0.05, 0.12]),
        obstacles=[box("left", [0.52, 0.16, 0.08], [0.06, 0.06, 0.16])],
    )


@pytest.fixture()
def short_episodes(monkeypatch):
    """Hand-made scenes instead of generated ones; skills stopped after 12 steps."""
    monkeypatch.setattr(rollouts, "validated_scene", box_scene)
    original = rollouts.SkillEpisodeRunner

    def runner(**kw):
        return original(**kw, execution=ExecutionConfig(task="grasp", max_steps=12))

    monkeypatch.setattr(rollouts, "SkillEpisodeRunner", runner)


@pytest.mark.slow
def test_a_scene_rolls_out_and_a_stored_rollout_replays(tmp_path, short_episodes):
    skill = tiny_skill(tmp_path / "skill")
    spec = RolloutSceneSpec(
        task="grasp",
        index=4,
        seed=9,
        env_type=2,
        split="test",
        skill=str(skill),
        starts=2,
        away=1,
    )
    record = run_rollout_scene(spec)
    record.validate()
    assert record.num_rollouts == 3 and record.looking_away.tolist() == [0, 0, 1]
    assert record.failure_reason[2] == LOOKING_AWAY and not record.success[2]
    assert record.steps[2] == 0 and (record.steps[:2] > 0).all()
    assert record.target_W.shape == (512, 3) and len(record.q_views) >= 1
    assert record.sampling["accepted"] == 2
    write_scene(tmp_path / "s.npz", record)
    stored = read_scene(tmp_path / "s.npz")
    again = replay_rollout(stored, 1)
    assert again.num_steps == stored.steps[1]
    assert again.failure_reason == stored.failure_reason[1]
    np.testing.assert_allclose(again.q[0], stored.q[1], atol=1e-9)
    with pytest.raises(ValueError, match="camera-away negative"):
        replay_rollout(stored, 2)


def test_a_scene_without_a_start_is_an_outcome(tmp_path, monkeypatch):
    skill = tiny_skill(tmp_path / "skill")

    def far(spec):
        scene = box_scene(spec)
        scene.target.X_WO = Transform(RigidTransform([1.6, 0.0, 0.06]))
        return scene

    monkeypatch.setattr(rollouts, "validated_scene", far)
    spec = RolloutSceneSpec(
        task="grasp",
        index=0,
        seed=1,
        env_type=1,
        split="test",
        skill=str(skill),
        starts=1,
        away=0,
    )
    outcome = rollout_scene_outcome(spec)
    assert type(outcome).__name__ == "SceneFailure"
    assert outcome.reason.startswith(("TargetNotVisibleError", "NoStartError"))
