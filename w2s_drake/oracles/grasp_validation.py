"""Physics re-validation of grasp annotations in the station: reach, close, lift,
shake, then the grasp oracle itself through the skill execution. Results are cached
next to the annotations, per object and grasp, or (the open episodes) per object,
scene and grasp: a verdict depends on the object's pose (IK reach, the shake's
physics), so an episode reuses only verdicts of its own scene and is a function of
its spec alone, whatever earlier runs on the machine cached.

The seed re-validated ACRONYM's grasps in physics for its gripper; we do the same for
ours: the arm goes by IK to the pre-grasp, moves in to the grasp, closes with the
station's force limit, lifts 10 cm and shakes the wrist; the grasp is valid iff the
object is still 5 cm above its start at the end and the hand touched nothing else,
and the closed-loop grasp oracle, started at the pre-grasp, succeeds with it too.
"""

import hashlib
import itertools
import json
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.trajectories import PiecewisePolynomial

from w2s_drake.datasets.episode import EpisodeSpec
from w2s_drake.fileio import atomic_write_json
from w2s_drake.oracles.grasp_annotations import ANNOTATION_VERSION
from w2s_drake.oracles.waypoint_oracle import (
    OracleConfig,
    WaypointOracle,
    grasp_waypoints,
)
from w2s_drake.robot import panda
from w2s_drake.robot.inverse_kinematics import IkError, solve_tcp_ik
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.skills.skill_episode import execute_skill_episode
from w2s_drake.station.diagrams import MakeTrajectoryFollowingDiagram
from w2s_drake.station.station import MakeRobotDiagram, MakeStation, StationConfig

PREGRASP = 0.08
# Bump when the validation or the contact physics changes, so cached verdicts are
# not reused (3: soft hydroelastic finger pads).
VALIDATION_VERSION = 3


def validate_grasp_in_station(
    scene: sp.SceneSpec,
    X_WG: RigidTransform,
    *,
    width: float,
    closed_loop=True,
    decomposition: DecompositionConfig | None = None,
) -> tuple[bool, str]:
    """Runs reach-close-lift-shake on the scene's target, then (if ``closed_loop``)
    the grasp oracle from the pre-grasp; (valid, reason). ``decomposition``: the
    coacd settings and cache of the scene's meshes."""
    robot, model = MakeRobotDiagram(
        scene=scene, static_objects=True, decomposition=decomposition
    )
    X_WPre = X_WG @ RigidTransform([0, 0, -PREGRASP])
    try:
        q_pre = solve_tcp_ik(
            robot=robot,
            model=model,
            X_WTcp=X_WPre,
            q_seed=panda.Q_HOME,
            min_distance=0.005,
        )
        q_grasp = solve_tcp_ik(robot=robot, model=model, X_WTcp=X_WG, q_seed=q_pre)
        X_WLift = RigidTransform([0, 0, 0.1]) @ X_WG
        q_lift = solve_tcp_ik(robot=robot, model=model, X_WTcp=X_WLift, q_seed=q_grasp)
    except IkError as e:
        return False, f"unreachable: {e}"
    shake = q_lift.copy()
    shake[6] = np.clip(shake[6] + 0.6, panda.Q_LOWER[6], panda.Q_UPPER[6])
    shake2 = q_lift.copy()
    shake2[6] = np.clip(shake2[6] - 0.6, panda.Q_LOWER[6], panda.Q_UPPER[6])
    shake2[5] = np.clip(shake2[5] + 0.3, panda.Q_LOWER[5], panda.Q_UPPER[5])
    t = np.array([0.0, 0.8, 1.4, 2.2, 2.6, 3.0, 3.4])
    q_knots = np.column_stack([q_pre, q_grasp, q_grasp, q_lift, shake, shake2, q_lift])
    q_traj = PiecewisePolynomial.CubicHermite(t, q_knots, np.zeros_like(q_knots))
    w_open = min(2 * panda.FINGER_MAX, width + 0.02)
    width_traj = PiecewisePolynomial.FirstOrderHold(
        [0.0, 0.8, 1.2, 3.4], np.array([[w_open, w_open, 0.0, 0.0]])
    )
    config = StationConfig(q0=list(q_pre), gripper_width0=w_open)
    try:
        station = MakeStation(scene=scene, config=config, decomposition=decomposition)
    except sp.SceneSpecError as e:
        return False, f"start in collision: {e}"
    diagram, _ = MakeTrajectoryFollowingDiagram(
        station=station, q_traj=q_traj, width_traj=width_traj
    )
    context = diagram.CreateDefaultContext()
    station.set_default_state(context)
    plant_context = station.plant.GetMyContextFromRoot(context)
    body = station.plant.get_body(station.scene_bodies.target)
    z0 = body.EvalPoseInWorld(plant_context).translation()[2]
    Simulator(diagram, context).AdvanceTo(t[-1])
    z1 = body.EvalPoseInWorld(plant_context).translation()[2]
    if z1 < z0 + 0.05:
        return False, f"object not held after the shake (lifted {z1 - z0:.3f} m)"
    if not closed_loop:
        return True, ""
    return _closed_loop_check(scene, X_WG, q_pre, decomposition)


def _closed_loop_check(scene, X_WG, q_pre, decomposition) -> tuple[bool, str]:
    """The grasp oracle itself, from the pre-grasp, through the shared skill
    execution: a grasp that survives the shake but slips when the closed-loop
    approach and the executor's gripper close on it is no use to the oracle."""
    # Imported here: the oracle modules import this one.

    record = execute_skill_episode(
        spec=EpisodeSpec(task="grasp", index=0, seed=0),
        scene=scene,
        q0=q_pre,
        policy=WaypointOracle(grasp_waypoints(X_WG, PREGRASP), OracleConfig()),
        object_source="grasp validation",
        timings={},
        decomposition=decomposition,
    )
    if not record.success:
        return False, f"closed-loop oracle failed: {record.failure_reason}"
    return True, ""


def scene_digest(scene: sp.SceneSpec) -> str:
    """A short SHA-256 of the scene's YAML, to key verdicts validated in it."""
    return hashlib.sha256(sp.scene_to_yaml(scene).encode()).hexdigest()[:16]


class GraspValidityCache:
    """JSON of {grasp key: [valid, reason]} in the cache folder: per object
    (``source``), or with ``scene`` per object and the scene the grasps are
    validated in (its scene_digest in the file name), so that no verdict of one pose
    is reused at another."""

    def __init__(
        self, cache_root: Path, source: str, *, scene: sp.SceneSpec | None = None
    ):
        name = source.replace("/", "_")
        if scene is not None:
            name = f"{name}@scene_{scene_digest(scene)}"
        version = f"v{ANNOTATION_VERSION}.{VALIDATION_VERSION}"
        self.path = cache_root / "grasps" / f"{version}_{name}_valid.json"
        self._data = json.loads(self.path.read_text()) if self.path.is_file() else {}

    def get(self, index: int | str):
        value = self._data.get(str(index))
        return None if value is None else (bool(value[0]), str(value[1]))

    def put(self, index: int | str, valid: bool, reason: str) -> None:
        self._data[str(index)] = [valid, reason]
        # Re-read and merge, so parallel workers on the same object lose nothing.
        if self.path.is_file():
            on_disk = json.loads(self.path.read_text())
            on_disk.update(self._data)
            self._data = on_disk
        atomic_write_json(self.path, self._data)


def iter_valid_grasps(
    candidates,
    *,
    scene: sp.SceneSpec,
    widths: list[float],
    cache: GraspValidityCache,
    max_validations: int,
    decomposition: DecompositionConfig | None = None,
    validate: bool = True,
):
    """Yields the (index, X_WG) candidates that are physically valid, in order,
    examining at most ``max_validations`` candidates (then the search stops): each
    one's verdict is read from the cache, or validated in the station and cached.
    The budget counts every examined candidate, cached or not, so a warm cache only
    saves time and never changes which candidates are examined or what is yielded.
    ``validate`` off yields every candidate, the cache untouched
    (RolloutConfig.validate_grasps)."""
    if not validate:
        yield from candidates
        return
    for index, X_WG, valid in grasp_verdicts(
        candidates,
        scene=scene,
        widths=widths,
        cache=cache,
        max_validations=max_validations,
        decomposition=decomposition,
    ):
        if valid:
            yield index, X_WG


def grasp_verdicts(
    candidates,
    *,
    scene: sp.SceneSpec,
    widths: list[float],
    cache: GraspValidityCache,
    max_validations: int,
    decomposition: DecompositionConfig | None = None,
):
    """Yields (index, X_WG, valid) for each of the first ``max_validations``
    (index, X_WG) candidates, in order: its verdict read from the cache, or
    validated in the station and cached. The budget counts every examined
    candidate, cached or not (iter_valid_grasps keeps the valid ones). Lazy: a
    candidate is drawn only after the previous verdict was taken."""
    for index, X_WG in itertools.islice(candidates, max_validations):
        known = cache.get(index)
        if known is None:
            known = validate_grasp_in_station(
                scene, X_WG, width=widths[index], decomposition=decomposition
            )
            cache.put(index, *known)
        yield index, X_WG, known[0]
