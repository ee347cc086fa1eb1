"""Place episodes from any start (api.run_episode with held=): the held object is put
in the hand at the start with the oracle's grasp kept (HeldInHand.scene_at, over
oracles.place_episode.held_in_hand), checked in the station's state at t=0; and
(slow) the oracle and the learnt place skill run from a sampled start that is not
the oracle's, to an outcome."""

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RollPitchYaw
from w2s_test_meshes import write_tray_obj

import w2s_drake
from w2s_drake import api
from w2s_drake.oracles.episode_setup import oracle_diff_ik
from w2s_drake.robot import panda
from w2s_drake.scenes.spec import scene_to_yaml

PLACE_SKILL = w2s_drake.MODELS_DIR / "skills" / "place_cpu"
# Near where the place skill's demonstrations start: the TCP 15-40 cm from the
# container, the camera looking down at it from 35-80 degrees (skills.start_pose).
PLACE_DOMAIN = api.StartDomain(
    task="place", distance_m=[0.2, 0.4], view_angle_rad=0.3, elevation_rad=[0.6, 1.4]
)


def _object(name, shape, p, **kw):
    return api.SceneObject(
        name=name, shape=shape, X_WO=Transform(RigidTransform(p)), **kw
    )


def _held_in_station(scene, q, width):
    """X_EO of the scene's target in the station's state at t=0 with the arm at q,
    the fingers at ``width`` (as SkillEpisodeRunner starts an episode)."""
    station = api.build_station(
        scene, api.StationConfig(q0=list(q), gripper_width0=width)
    )
    context = station.diagram.CreateDefaultContext()
    station.start_episode(context, seed=0)
    plant = station.plant
    plant_context = plant.GetMyContextFromRoot(context)
    tcp = plant.GetFrameByName(station.panda.tcp_frame, station.panda.instance)
    X_WO = plant.get_body(station.scene_bodies.target).EvalPoseInWorld(plant_context)
    return tcp.CalcPoseInWorld(plant_context).inverse() @ X_WO


def _assert_pose_near(X_A, X_B, *, tol_m=1e-3, tol_rad=1e-3):
    assert np.linalg.norm(X_A.translation() - X_B.translation()) < tol_m
    angle = (X_A.rotation().inverse() @ X_B.rotation()).ToAngleAxis().angle()
    assert abs(angle) < tol_rad


def test_the_held_object_is_in_the_hand_at_any_start():
    held_obj = _object("target", api.Box(size=[0.04, 0.04, 0.08]), [0.3, 0.4, 0.04])
    container = _object(
        "container", api.Box(size=[0.2, 0.2, 0.02]), [0.5, 0.0, 0.01], fixed=True
    )
    scene = api.SceneSpec(
        env_type=1, seed=3, task="place", target=held_obj, container=container
    )
    # The box between the fingers, 2 cm past the TCP, tilted about their closing
    # axis (E's y, so its 4 cm across them stay 4 cm).
    X_EO = RigidTransform(RollPitchYaw(0.0, 0.3, 0.0), [0.0, 0.0, 0.02])
    held = api.HeldInHand(
        width=0.042, points_O=np.zeros((1, 3)), geometry=None, X_EO=X_EO
    )
    q_other = panda.Q_HOME + np.array([0.4, -0.3, 0.2, 0.3, -0.2, 0.25, 0.5])
    for q in (panda.Q_HOME, q_other):
        posed = held.scene_at(scene, q)
        _assert_pose_near(_held_in_station(posed, q, held.width), X_EO)
        # Through the scene YAML an episode record keeps, too.
        again = api.scene_from_yaml(scene_to_yaml(posed))
        assert again.target.X_WO.GetDeterministicValue().IsNearlyEqualTo(
            posed.target.X_WO.GetDeterministicValue(), 1e-9
        )
    # The scene given is left as it was: the object still waits on the table.
    assert scene.target.X_WO.GetDeterministicValue().translation()[2] == 0.04
    with pytest.raises(ValueError, match="q: need 7 finite joint angles"):
        held.scene_at(scene, [0.0] * 6)


@pytest.mark.slow
def test_place_runs_from_a_sampled_start_not_the_oracles(tmp_path, monkeypatch):
    # A throw-away cache for the tray's decomposition and the box's grasps.
    monkeypatch.setenv("W2S_DRAKE_CACHE", str(tmp_path / "cache"))
    tray = _object(
        "container",
        api.Mesh(path=write_tray_obj(tmp_path / "tray.obj")),
        [0.5, 0.0, 0.025],
        mass=0.3,
    )
    box = _object(
        "target", api.Box(size=[0.04, 0.04, 0.08]), [0.3, 0.42, 0.04], mass=0.15
    )
    scene = api.SceneSpec(env_type=1, seed=4, task="place", target=box, container=tray)
    start = api.oracle_start(scene)
    assert start, start.verdict.reason
    samples, report = api.sample_starts(
        scene, PLACE_DOMAIN, 1, rng=np.random.default_rng(0)
    )
    q = samples[0].q
    assert np.max(np.abs(q - start.q0)) > 0.05, report.summary()
    X_WE = oracle_diff_ik().tcp_pose(q)
    policies = {
        "oracle": start.oracle(q0=q),
        "learnt": api.load_policy(PLACE_SKILL, task="place"),
    }
    for name, policy in policies.items():
        record = api.run_episode(scene, policy, q, held=start.held)
        # The episode started with the object in the hand at q, the grasp kept
        # (the scene it ran in; the station starts from it, as the test above
        # checks).
        ran = api.scene_from_yaml(record.scene_yaml)
        X_EO = X_WE.inverse() @ ran.target.X_WO.GetDeterministicValue()
        _assert_pose_near(X_EO, start.held.X_EO)
        assert record.num_steps > 0
        assert record.success or record.failure_reason, name
