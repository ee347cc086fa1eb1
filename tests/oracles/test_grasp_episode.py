"""Oracle episodes through the shared skill execution in the station."""

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix

from w2s_drake.datasets.episode import EpisodeSpec
from w2s_drake.evaluation.station_demo import StationDemoConfig, demo_scene
from w2s_drake.oracles.grasp_episode import grasp_oracle_completes
from w2s_drake.oracles.oracle_episode import run_oracle_episode
from w2s_drake.oracles.waypoint_oracle import (
    OracleConfig,
    WaypointOracle,
    grasp_waypoints,
)
from w2s_drake.robot import panda
from w2s_drake.robot.inverse_kinematics import solve_tcp_ik
from w2s_drake.skills.skill_episode import execute_skill_episode
from w2s_drake.skills.start_pose import start_pose
from w2s_drake.station.station import MakeRobotDiagram


def _box_episode(seed=0):
    scene = demo_scene(StationDemoConfig(box_yaw_deg=0.0))
    X_WO = scene.target.X_WO.GetDeterministicValue()
    # Top-down grasp across the box's x, 2 cm below its top.
    R_WG = RotationMatrix(np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1.0]]))
    X_WG = RigidTransform(R_WG, X_WO.translation() + [0, 0, 0.03])
    rng = np.random.default_rng(seed)
    robot, model = MakeRobotDiagram(scene=scene, static_objects=True)
    while True:
        X_WE0 = start_pose(rng, X_WO.translation())
        try:
            q0 = solve_tcp_ik(
                robot=robot, model=model, X_WTcp=X_WE0, q_seed=panda.Q_HOME
            )
            break
        except Exception:
            continue
    spec = EpisodeSpec(task="grasp", index=0, seed=seed)
    policy = WaypointOracle(grasp_waypoints(X_WG, 0.08), OracleConfig())
    return execute_skill_episode(
        spec=spec, scene=scene, q0=q0, policy=policy, object_source="box", timings={}
    )


def test_grasp_oracle_lifts_a_box_and_records_a_consistent_episode():
    record = _box_episode()
    assert record.success, record.failure_reason
    assert not record.collision
    record.validate()
    T = record.num_steps
    assert 10 < T < 200
    # The gripper label is 1 exactly once, at the last step; the cloud is seen.
    assert record.gripper.tolist() == [0] * (T - 1) + [1]
    assert (record.target_raw_count > 0).mean() > 0.8
    # Actions are small relative motions (<= 5 mm, <= 1/30 rad per step)...
    steps = np.linalg.norm(record.actions[:, :3, 3], axis=1)
    assert steps.max() <= 0.15 / 30 + 1e-9
    # ... and the robot follows them: the measured next frame is near X_WE a.
    predicted = record.X_WE[:-2] @ record.actions[:-2]
    err = np.linalg.norm(predicted[:, :3, 3] - record.X_WE[1:-1, :3, 3], axis=1)
    assert np.median(err) < 3e-3


def test_episodes_are_deterministic():
    a, b = _box_episode(seed=3), _box_episode(seed=3)
    np.testing.assert_array_equal(a.X_WE, b.X_WE)
    np.testing.assert_array_equal(a.target_cloud_E, b.target_cloud_E)


@pytest.mark.slow
@pytest.mark.parametrize("task", ["grasp", "place"])
def test_library_oracle_episode_runs_end_to_end(task):
    # Cold caches: grasp sampling and physics validation of new objects included.
    record = run_oracle_episode(EpisodeSpec(task=task, index=0, seed=11, split="val"))
    record.validate()
    assert record.num_steps > 5
    assert record.object_source
    if record.success:
        assert record.gripper[-1] == 1
    if task == "grasp" and record.gripper[-1] == 1:
        # The start is behind the grasp's pre-grasp with the fingers pointing at the
        # grasp, where the TCP is when the gripper closes (within 2 mm): 12-28 cm
        # from the start, straight ahead (IK and settling allow a few degrees).
        p_start, p_grasp = record.X_WE[0, :3, 3], record.X_WE[-1, :3, 3]
        distance = np.linalg.norm(p_grasp - p_start)
        assert 0.12 - 0.01 < distance < 0.28 + 0.01
        direction = (p_grasp - p_start) / distance
        tilt = np.degrees(np.arccos(np.clip(record.X_WE[0, :3, 2] @ direction, -1, 1)))
        assert tilt < 5.0


def test_scene_oracle_rejects_an_ungraspable_target(tmp_path, monkeypatch):
    monkeypatch.setenv("W2S_DRAKE_CACHE", str(tmp_path))
    scene = demo_scene(StationDemoConfig())
    # 9 cm on every side: wider than the open hand.
    scene.target.shape.size = [0.09, 0.09, 0.09]
    scene.target.X_WO = Transform(RigidTransform([0.55, 0.05, 0.045]))
    verdict = grasp_oracle_completes(scene)
    assert not verdict and verdict.reason.startswith("no grasp at all")
    with pytest.raises(ValueError, match="grasp scene"):
        scene.task = "place"
        grasp_oracle_completes(scene)


@pytest.mark.slow
def test_scene_oracle_completes_the_demo_scene(tmp_path, monkeypatch):
    monkeypatch.setenv("W2S_DRAKE_CACHE", str(tmp_path))
    assert grasp_oracle_completes(demo_scene(StationDemoConfig()))


@pytest.mark.slow
def test_an_object_coacd_cannot_decompose_is_drawn_again(monkeypatch):
    """The first object drawn fails to decompose; the episode draws another (and a
    library object that comes to rest) instead of failing."""
    from w2s_drake.scenes import library as lib
    from w2s_drake.scenes.decomposition import DecompositionError

    calls = []
    real = lib.LibraryObject.scene_object

    def scene_object(self, **kw):
        calls.append(self.source)
        if len(calls) == 1:
            raise DecompositionError(f"{self.source}: coacd was killed by SIGABRT")
        return real(self, **kw)

    monkeypatch.setattr(lib.LibraryObject, "scene_object", scene_object)
    record = run_oracle_episode(EpisodeSpec(task="grasp", index=0, seed=5, split="val"))
    assert len(calls) >= 2
    assert record.object_source != "" and record.num_steps > 0


def test_a_decomposition_error_names_the_mesh(tmp_path, monkeypatch):
    import trimesh

    from w2s_drake.scenes import decomposition as dec

    path = tmp_path / "ring.obj"
    trimesh.creation.annulus(0.02, 0.04, 0.02).export(path)

    def crash(mesh, config=None):
        raise dec.DecompositionError("coacd was killed by SIGABRT")

    monkeypatch.setattr(dec, "prepare_mesh", crash)
    config = dec.DecompositionConfig(cache_dir=str(tmp_path / "cache"))
    with pytest.raises(dec.DecompositionError, match="^ring_stack/0/0: coacd"):
        dec.prepare_mesh_file(path, config=config, field="ring_stack/0/0")


@pytest.mark.slow
def test_an_oracle_validated_cubby_grasp_scene_is_generated():
    """A cubby (env type 6) grasp scene that the oracle completes: the way in is
    through the open side, from a start behind the grasp's pre-grasp."""
    import collections

    from w2s_drake.scenes.generator import generate_scene

    rejections = collections.Counter()
    scene = generate_scene(
        env_type=6,
        seed=1,
        task="grasp",
        oracle=grasp_oracle_completes,
        rejections=rejections,
    )
    assert scene.env_type == 6
    assert {"cubby_top", "cubby_back"} <= {p.name for p in scene.structure}
    # Every rejection says why; the verdict in the kept scene is reproducible.
    assert all(why for why in rejections)
    assert grasp_oracle_completes(scene)
