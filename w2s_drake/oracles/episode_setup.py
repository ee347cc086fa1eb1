"""What the oracle episodes share to set themselves up: library objects put down on
the table, grasps usable there, start IK, kinematic dry runs of the oracle.
"""

import dataclasses as dc

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix

from w2s_drake.oracles.grasp_annotations import Grasp
from w2s_drake.oracles.waypoint_oracle import (
    OracleConfig,
)
from w2s_drake.robot import panda
from w2s_drake.robot.inverse_kinematics import IkError, solve_tcp_ik
from w2s_drake.scenes import library as lib
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import (
    DecompositionConfig,
    DecompositionError,
    prepare_mesh_file,
    prepare_mesh_shape,
)
from w2s_drake.scenes.placement import (
    UnstableRestError,
    collision_points,
    rest_pose,
    settled_on_table,
)
from w2s_drake.scenes.user_object import PreparedUserObject, UserObject
from w2s_drake.skills.skill_execution import (
    TcpDiffIk,
    kinematic_dry_run,
)
from w2s_drake.station.station import (
    MakeRobotDiagram,
)

TARGET_RGBA = [0.15, 0.75, 0.2, 1.0]


# Where open-scene targets are placed: distance from the base (m), bearing (rad).
TARGET_RADIUS = (0.42, 0.62)


TARGET_BEARING = (-0.6, 0.6)


# Why a drawn library object is unusable, and the episode draws another: it does not
# come to rest on the table, or coacd crashed on its mesh (a few ring_stack meshes;
# their fallback decomposition is not used in the open episodes).
UNUSABLE_OBJECT = (UnstableRestError, DecompositionError)


# Largest tilt of an object as it is put down on the table, rad.
PLACEMENT_TILT = np.deg2rad(2.0)


class EpisodeSetupError(RuntimeError):
    """The episode could not be set up (no grasp, no reachable start)."""


def table_object(
    rng: np.random.Generator,
    *,
    kind: str,
    name: str,
    rgba: list[float],
    split: str,
    radius: tuple[float, float],
    bearing: tuple[float, float],
    decomposition: DecompositionConfig,
    user: UserObject | None = None,
) -> tuple[sp.SceneObject, "lib.LibraryObject | PreparedUserObject"]:
    """A random library object of ``kind`` (or the ``user``'s object, on a resting
    pose drawn by rng) standing upright on the table with a random yaw, at a random
    distance (m) and bearing (rad) from the robot base."""
    if user is None:
        instance = lib.sample_object(rng, kind=kind, split=split)
    else:
        field = "target_object" if kind == "graspable" else "container_object"
        seed = int(rng.integers(2**31))
        instance = user.prepare(seed=seed, config=decomposition, field=field)
    obj = instance.scene_object(name=name, rgba=rgba, config=decomposition)
    prepared = prepare_mesh_file(obj.shape.path, config=decomposition)
    if prepared.fallback and user is None:
        # As before fallbacks existed: an object coacd cannot decompose is drawn
        # again, so the demonstration episodes are what they were.
        raise DecompositionError(f"{instance.source}: {prepared.fallback}")
    points = collision_points(obj.shape, decomposition)
    r, phi = rng.uniform(*radius), rng.uniform(*bearing)
    # Put down with a small placement error (up to PLACEMENT_TILT) so that an
    # object upright in an unstable pose falls over before the episode, not in it.
    axis = rng.uniform(-np.pi, np.pi)
    tilt = RotationMatrix(
        AngleAxis(rng.uniform(0, PLACEMENT_TILT), [np.cos(axis), np.sin(axis), 0.0])
    )
    R_WO = tilt @ RotationMatrix.MakeZRotation(rng.uniform(-np.pi, np.pi))
    obj.X_WO = Transform(
        rest_pose(points, R_WO, (r * np.cos(phi), r * np.sin(phi)), 0.0)
    )
    obj.X_WO = Transform(settled_on_table(obj, decomposition=decomposition))
    return obj, instance


def open_grasp_scene(
    rng: np.random.Generator,
    *,
    split: str,
    decomposition: DecompositionConfig,
    user: UserObject | None = None,
):
    """A target from the library (or the ``user``'s object), upright with a random
    yaw, alone on the table; the scene and the library or prepared user object."""
    target, instance = table_object(
        rng,
        kind="graspable",
        name="target",
        rgba=TARGET_RGBA,
        split=split,
        radius=TARGET_RADIUS,
        bearing=TARGET_BEARING,
        decomposition=decomposition,
        user=user,
    )
    scene = sp.SceneSpec(env_type=0, seed=0, task="grasp", target=target)
    return scene, instance


def world_grasps(
    grasps: list[Grasp], X_WO: RigidTransform
) -> list[tuple[int, RigidTransform]]:
    """Grasps usable on the table: from above (within 60 degrees of straight down),
    fingertips and pre-grasp clear of the table; both finger orderings."""
    out = []
    flip = RigidTransform(RotationMatrix.MakeZRotation(np.pi))
    for i, grasp in enumerate(grasps):
        X_WG = X_WO @ RigidTransform(grasp.pose())
        z = X_WG.rotation().col(2)
        if z[2] > -np.cos(np.deg2rad(60)):
            continue
        # Lowest fingertip corner: fingertips are 9 mm past the TCP, pads 2 cm wide.
        tips = [
            X_WG @ np.array([sx * 0.01, sy * (grasp.width / 2 + 0.018), 0.009])
            for sx in (-1, 1)
            for sy in (-1, 1)
        ]
        if min(p[2] for p in tips) < 0.004:
            continue
        out.append((i, X_WG))
        out.append((i, X_WG @ flip))
    return out


@dc.dataclass(frozen=True)
class RolloutConfig:
    """Oracle episode settings."""

    oracle: OracleConfig = OracleConfig()
    max_object_tries: int = 12
    max_start_tries: int = 12
    max_grasp_validations: int = 4
    # Validate an episode's grasp in physics before the episode (the default), or
    # let the episode itself be the test: a grasp that fails in physics then fails
    # its episode, recorded as a failed attempt, instead of the next grasp being
    # tried. Off makes a banded grasp demonstration about 1.7x cheaper (the
    # validation was 18 of its 36 s with a cold cache) at the cost of those
    # failures; the cache of verdicts is neither read nor written, so the episode
    # does not depend on what earlier runs validated. Demonstrations only: the
    # scene checks always validate.
    validate_grasps: bool = True
    # coacd settings (timeout, fallback) and cache of every mesh the episode or
    # scene check prepares, in its own diagrams and stations too (default: $W2S_*
    # environment, see scenes.decomposition).
    decomposition: DecompositionConfig = dc.field(default_factory=DecompositionConfig)


def home_tcp_rotation(robot, model) -> RotationMatrix:
    """R_WE of the TCP with the arm at panda.Q_HOME (the grasp ranking's nominal
    orientation)."""
    plant = robot.plant()
    context = plant.CreateDefaultContext()
    q = plant.GetPositions(context)
    q[panda.arm_joint_indices(plant, model.instance)] = panda.Q_HOME
    plant.SetPositions(context, q)
    tcp = plant.GetFrameByName(model.tcp_frame, model.instance)
    return tcp.CalcPoseInWorld(context).rotation()


def oracle_diff_ik() -> TcpDiffIk:
    """The arm alone with the skill execution's diff IK, for oracle dry runs."""
    robot, model = MakeRobotDiagram(scene=None)
    return TcpDiffIk(plant=robot.plant(), model=model, dt=1 / 30, velocity_scale=0.5)


def oracle_reaches(
    diff_ik, policy, q0, *, limit_margin: float | None = None, path=None
) -> bool:
    """True if the oracle ``policy``, run kinematically from q0, gets to its gripper
    action (its straight-line path does not run into a joint limit); with
    ``limit_margin``, also only if it ends that many rad inside every joint limit.
    With ``path`` (a list), the joint angles of every step are appended to it."""
    reached, q = kinematic_dry_run(
        diff_ik=diff_ik, policy=policy, q0=q0, max_steps=200, path=path
    )
    if not reached or limit_margin is None:
        return reached
    m = limit_margin
    return bool(np.all(q > panda.Q_LOWER + m) and np.all(q < panda.Q_UPPER - m))


def start_ik(
    robot,
    model,
    X_WE,
    *,
    gripper_width=2 * panda.FINGER_MAX,
    min_distance=None,
    limit_margin=0.2,
):
    """Joint angles for a start pose (2 mm, 0.03 rad), or None when IK fails or the
    solution is within ``limit_margin`` rad of a joint limit (too close to move
    freely from)."""
    try:
        q = solve_tcp_ik(
            robot=robot,
            model=model,
            X_WTcp=X_WE,
            q_seed=panda.Q_HOME,
            position_tolerance=2e-3,
            angle_tolerance=0.03,
            gripper_width=gripper_width,
            min_distance=min_distance,
        )
    except IkError:
        return None
    margin = limit_margin
    if np.any(q < panda.Q_LOWER + margin) or np.any(q > panda.Q_UPPER - margin):
        return None
    return q


def target_mesh(obj: sp.SceneObject, decomposition: DecompositionConfig | None = None):
    """The object's mesh in its frame O (a trimesh), for grasp annotation: the
    library instance, the user's mesh as repaired (closed) and scaled for the
    simulation (prepared with ``decomposition``), or the primitive."""
    import trimesh

    shape = obj.shape
    if obj.source and obj.source.count("/") == 2:
        return lib.parse_source(obj.source).mesh()
    if isinstance(shape, sp.Mesh):
        prepared = prepare_mesh_shape(shape, config=decomposition)
        return trimesh.load(prepared.visual_path, force="mesh")
    if isinstance(shape, sp.Box):
        return trimesh.creation.box(shape.size)
    if isinstance(shape, sp.Cylinder):
        return trimesh.creation.cylinder(radius=shape.radius, height=shape.length)
    return trimesh.creation.icosphere(subdivisions=3, radius=shape.radius)
