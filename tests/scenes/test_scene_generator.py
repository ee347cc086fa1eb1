"""The scene generator: env types, determinism, place task, user meshes, bad input."""

from __future__ import annotations

import collections
import dataclasses as dc

import numpy as np
import pytest

from w2s_drake.scenes import scene_file
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.generator import (
    OBSTACLE_COUNTS,
    GenerationError,
    OracleHookError,
    OracleVerdict,
    generate_scene,
)
from w2s_drake.scenes.validation import validate_scene

STRUCTURE_PARTS = {1: (0, 0), 2: (0, 0), 3: (1, 2), 4: (4, 4), 5: (4, 5), 6: (4, 5)}


@pytest.mark.parametrize("env_type", [1, 2, 3, 4, 5, 6])
def test_each_env_type_gives_a_valid_scene(env_type, generator_config):
    scene = generate_scene(env_type=env_type, seed=1, config=generator_config)
    assert scene.env_type == env_type and scene.task == "grasp"
    lo, hi = OBSTACLE_COUNTS[env_type]
    assert lo <= len(scene.obstacles) <= hi
    p_lo, p_hi = STRUCTURE_PARTS[env_type]
    assert p_lo <= len(scene.structure) <= p_hi
    assert all(part.fixed for part in scene.structure)
    p_WT = np.array(scene.target.X_WO.translation)
    assert 0.3 < np.linalg.norm(p_WT[:2]) < 0.75  # in the reachable band
    report = validate_scene(scene, decomposition=generator_config.decomposition)
    assert report.ok, report.problems()
    if env_type == 2:  # dense: obstacles close around the target
        gaps = [
            np.linalg.norm(np.array(o.X_WO.translation)[:2] - p_WT[:2])
            for o in scene.obstacles
        ]
        assert max(gaps) < 0.35
    if env_type in (5, 6):  # the target sits under a board
        tops = [
            np.array(p.X_WO.translation)[2] for p in scene.structure if "top" in p.name
        ]
        assert tops and min(tops) > p_WT[2]


def test_same_seed_same_scene_and_yaml_round_trip(generator_config):
    a = generate_scene(env_type=3, seed=7, config=generator_config)
    b = generate_scene(env_type=3, seed=7, config=generator_config)
    text = sp.scene_to_yaml(a)
    assert text == sp.scene_to_yaml(b)
    assert sp.scene_to_yaml(scene_file.scene_from_yaml(text)) == text
    c = generate_scene(env_type=3, seed=8, config=generator_config)
    assert sp.scene_to_yaml(c) != text


def test_place_task_puts_the_container_in_the_structure(generator_config, tray_obj):
    config = dc.replace(generator_config, container_mesh=tray_obj)
    scene = generate_scene(env_type=6, seed=0, task="place", config=config)
    assert scene.container is not None and scene.container.shape.path == tray_obj
    assert scene.target.source.split("/")[0] in generator_config.categories
    # The container stands inside the cubby, under its top board.
    p_WC = np.array(scene.container.X_WO.translation)
    top = next(p for p in scene.structure if p.name == "cubby_top")
    p_top = np.array(top.X_WO.translation)
    assert p_top[2] > p_WC[2] and np.linalg.norm(p_top[:2] - p_WC[:2]) < 0.2
    assert validate_scene(scene, decomposition=config.decomposition).ok


def test_user_obj_as_target_and_as_obstacle(generator_config, cup_obj):
    config = dc.replace(
        generator_config, target_mesh=cup_obj, obstacle_meshes=[cup_obj]
    )
    scene = generate_scene(env_type=1, seed=2, config=config)
    assert scene.target.shape.path == cup_obj and scene.target.source == "user"
    users = [o for o in scene.obstacles if o.name == "user_obstacle_0"]
    assert len(users) == 1 and users[0].shape.path == cup_obj
    assert validate_scene(scene, decomposition=config.decomposition).ok


def test_oracle_hook_rejects_scenes(generator_config):
    calls = []

    def picky(scene: sp.SceneSpec) -> bool:
        calls.append(sp.scene_to_yaml(scene))
        return len(calls) >= 3

    scene = generate_scene(env_type=1, seed=0, config=generator_config, oracle=picky)
    assert len(calls) == 3 and sp.scene_to_yaml(scene) == calls[-1]
    assert len(set(calls)) == 3  # each attempt is a new scene
    config = dc.replace(generator_config, max_attempts=2)
    with pytest.raises(GenerationError, match="the oracle failed"):
        generate_scene(env_type=1, seed=0, config=config, oracle=lambda s: False)


def test_a_place_oracle_held_object_condition_redraws_the_held_object(
    generator_config, tray_obj
):
    config = dc.replace(generator_config, container_mesh=tray_obj, max_attempts=2)
    seen, scenes = [], []

    def oracle(scene):
        scenes.append(scene)
        return True

    def never(obj, decomposition):
        seen.append(obj.source)
        return False

    oracle.held_object_ok = never
    with pytest.raises(GenerationError, match="with a grasp the oracle holds"):
        generate_scene(env_type=1, seed=3, task="place", config=config, oracle=oracle)
    # At most ten draws per attempt (those too wide are not asked), no scene made.
    assert not scenes and 0 < len(seen) <= 20
    # Accepting all but the first object drawn: the scene holds another one.
    first = seen[0]
    oracle.held_object_ok = lambda obj, decomposition: obj.source != first
    scene = generate_scene(
        env_type=1, seed=3, task="place", config=config, oracle=oracle
    )
    assert scenes == [scene] and scene.target.source != first


def test_an_oracle_verdict_says_why_and_rejections_are_counted(generator_config):
    verdicts = iter(
        [OracleVerdict(False, "no reachable start"), OracleVerdict(True, "")]
    )
    rejections = collections.Counter({"left from before": 5})
    generate_scene(
        env_type=1,
        seed=0,
        config=generator_config,
        oracle=lambda s: next(verdicts),
        rejections=rejections,
    )
    assert rejections == {"the oracle failed in the scene: no reachable start": 1}
    config = dc.replace(generator_config, max_attempts=2)
    with pytest.raises(GenerationError, match=r"scene: no grasp at all \(2x\)"):
        generate_scene(
            env_type=1,
            seed=0,
            config=config,
            oracle=lambda s: OracleVerdict(False, "no grasp at all"),
        )


def test_every_rejected_attempt_is_reported_and_all_reasons_are_named(
    generator_config,
):
    seen = []
    config = dc.replace(generator_config, max_attempts=3)
    reasons = ["no grasp at all", "no reachable start", "no room to lift"]
    verdicts = iter(OracleVerdict(False, why) for why in reasons)
    with pytest.raises(GenerationError) as raised:
        generate_scene(
            env_type=1,
            seed=0,
            config=config,
            oracle=lambda s: next(verdicts),
            on_rejection=lambda attempt, why: seen.append((attempt, why)),
        )
    assert [a for a, _ in seen] == [0, 1, 2]
    assert [why for _, why in seen] == [
        f"the oracle failed in the scene: {why}" for why in reasons
    ]
    for why in reasons:  # all of them, not only the three most frequent
        assert f"{why} (1x)" in str(raised.value)


def test_an_oracle_hook_that_raises_is_reported_as_such(generator_config):
    def broken_oracle(scene):
        raise KeyError("grasp cache")

    with pytest.raises(OracleHookError) as raised:
        generate_scene(
            env_type=1, seed=0, config=generator_config, oracle=broken_oracle
        )
    message = str(raised.value)
    assert "attempt 0: the oracle hook broken_oracle raised KeyError" in message
    assert "\n" not in message
    assert isinstance(raised.value.__cause__, KeyError)
    assert not isinstance(raised.value, GenerationError)  # not a skippable seed


def test_impossible_placement_gives_up_with_a_clear_message(generator_config):
    config = dc.replace(
        generator_config, obstacle_count=[60, 60], max_attempts=2, placement_tries=3
    )
    with pytest.raises(
        GenerationError, match=r"no valid scene after 2 attempts: placed only"
    ):
        generate_scene(env_type=2, seed=0, config=config)


def test_bad_requests(generator_config):
    with pytest.raises(sp.SceneSpecError, match="env_type: 7"):
        generate_scene(env_type=7, seed=0, config=generator_config)
    with pytest.raises(sp.SceneSpecError, match="task: 'push'"):
        generate_scene(env_type=1, seed=0, task="push", config=generator_config)
    with pytest.raises(sp.SceneSpecError, match="categories: unknown"):
        dc.replace(generator_config, categories=["spaceship"])


@pytest.mark.slow
@pytest.mark.parametrize("task", ["grasp", "place"])
def test_many_seeds_of_every_type_are_valid(task, generator_config, tray_obj):
    config = dc.replace(generator_config, container_mesh=tray_obj)
    for env_type in range(1, 7):
        for seed in range(5):
            scene = generate_scene(
                env_type=env_type, seed=seed, task=task, config=config
            )
            report = validate_scene(scene, decomposition=config.decomposition)
            assert report.ok, (env_type, seed, report.problems())


def test_bad_user_mesh_names_the_option(generator_config, tmp_path):
    sheet = tmp_path / "sheet.obj"
    sheet.write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n")
    config = dc.replace(generator_config, obstacle_meshes=[str(sheet)])
    with pytest.raises(sp.SceneSpecError, match=r"obstacle_meshes\[0\]: .*degenerate"):
        generate_scene(env_type=1, seed=0, config=config)
