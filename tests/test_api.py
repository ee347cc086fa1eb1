"""The public API (w2s_drake/api.py): every name reaches the package lazily, the
occlusion-aware visibility check, bad input in one line, the learnt-policy loader,
and (slow) the oracle's returned start reproduces its success and runs a learnt
skill from the very same start."""

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

import w2s_drake
from w2s_drake import api
from w2s_drake.learning.checkpoint import CheckpointError
from w2s_drake.skills.start_pose import X_TcpCamera, camera_sees

SKILL = w2s_drake.MODELS_DIR / "skills" / "grasp_cpu"
DOMAIN = api.StartDomain(task="grasp", distance_m=[0.15, 0.30], view_angle_rad=0.25)


def box(name, p, size):
    return api.SceneObject(
        name=name, shape=api.Box(size=size), X_WO=Transform(RigidTransform(p))
    )


def test_the_package_reexports_exactly_the_api():
    assert sorted(w2s_drake.API) == sorted(api.__all__)
    for name in api.__all__:
        assert getattr(w2s_drake, name) is getattr(api, name)
    with pytest.raises(AttributeError, match="no attribute 'nothing_here'"):
        w2s_drake.nothing_here  # noqa: B018
    for name in api.__all__:  # each public function has a docstring example
        value = getattr(api, name)
        if callable(value) and getattr(value, "__module__", "") == api.__name__:
            assert "Example::" in (value.__doc__ or "") or isinstance(value, type)


def test_visibility_counts_occlusion_where_camera_sees_does_not():
    target = box("target", [0.55, 0.0, 0.06], [0.05, 0.05, 0.12])
    scene = api.SceneSpec(env_type=1, task="grasp", target=target)
    starts, _ = api.sample_starts(scene, DOMAIN, 1, rng=np.random.default_rng(0))
    q = starts[0].q
    seen = api.target_visibility(scene, q)
    assert seen and seen.pixels == starts[0].target_pixels
    assert seen.distance_m == pytest.approx(starts[0].distance_m)
    # A board halfway between the camera and the target hides it.
    view = api.KinematicView(scene=scene, margin_m=0.02)
    X_WC = view.X_WCamera(q)
    p_WT = view.p_WT
    p_WB = (X_WC.translation() + p_WT) / 2
    board = api.SceneObject(
        name="board",
        shape=api.Box(size=[0.2, 0.2, 0.2]),
        X_WO=Transform(RigidTransform(X_WC.rotation(), p_WB)),
    )
    hidden = api.SceneSpec(env_type=1, task="grasp", target=target, obstacles=[board])
    occluded = api.target_visibility(hidden, q)
    assert not occluded and occluded.pixels == 0
    assert occluded.distance_m == pytest.approx(seen.distance_m)
    # The field-of-view test alone still says the centre is in view.
    assert camera_sees(X_WC @ X_TcpCamera.inverse(), p_WT)


def test_run_episode_rejects_bad_input_in_one_line():
    target = box("target", [0.55, 0.0, 0.06], [0.05, 0.05, 0.12])
    scene = api.SceneSpec(env_type=1, task="grasp", target=target)
    with pytest.raises(ValueError, match="q0: need 7 finite joint angles"):
        api.run_episode(scene, policy=None, q0=[0.0] * 6)
    place = api.SceneSpec(env_type=1, task="place", target=target)
    with pytest.raises(ValueError, match="needs the held object and its grasp"):
        api.run_episode(place, policy=None, q0=np.zeros(7))


def test_load_policy_checks_the_checkpoint():
    skill = api.load_policy(SKILL)
    assert skill.task == "grasp"
    with pytest.raises(CheckpointError, match="is a grasp skill"):
        api.load_policy(SKILL, task="place")


@pytest.mark.slow
def test_the_oracles_start_reproduces_its_run_and_serves_a_learnt_skill(tmp_path):
    from w2s_drake.oracles.grasp_episode import grasp_oracle_completes

    config = api.GeneratorConfig(categories=["box", "cylinder"])
    scene = api.generate_scene(env_type=1, seed=0, config=config, oracle=True)
    start = api.oracle_start(scene)
    assert start and start.scene is scene and start.q0.shape == (7,)
    assert bool(grasp_oracle_completes(scene)) is True
    oracle = api.run_episode(scene, start.oracle(), start.q0)
    assert oracle.success and not oracle.collision, oracle.failure_reason
    video = tmp_path / "learnt.mp4"
    learnt = api.run_episode(
        scene, api.load_policy(SKILL, task="grasp"), start.q0, video_path=video
    )
    assert learnt.spec.seed == oracle.spec.seed == scene.seed
    assert learnt.num_steps > 0 and video.stat().st_size > 0
    assert learnt.success or learnt.failure_reason
