"""Reaching queries for the planning benchmark: scenes of the six env types and goals.

Scenes come from the project's generator (GeneratedScene) or are hand-made from
primitives (MakeBenchmarkScene) to mimic DESIGN §4's environment types: (1) open
table, (2) dense clutter, (3) walls beside the target, (4) open-top box, (5) shelf
with a board above, (6) cubby open on one side. Each query starts at Q_HOME; its
goal is an IK solution that puts the tool centre point near the target with the hand
pointing at it (from above, or through the opening of shelves and cubbies),
collision free with the planner's clearance. Everything is drawn from one numpy
Generator, so a seed fixes the whole set.
"""

from __future__ import annotations

import dataclasses as dc
import warnings

import numpy as np
import trimesh
from pydrake.common.schema import Rotation, Transform
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve

from w2s_drake.planning.collision_checker import (
    MakePlanningDiagram,
    PandaCollisionChecker,
)
from w2s_drake.robot.panda import FINGER_JOINTS, FINGER_MAX, Q_HOME, arm_joint_indices
from w2s_drake.scenes.generator import generate_scene
from w2s_drake.scenes.spec import (
    Box,
    Cylinder,
    SceneObject,
    SceneSpec,
    SceneSpecError,
    Sphere,
    mesh_scale,
)

# Structure board thickness, m.
BOARD = 0.02


@dc.dataclass
class ReachingQuery:
    """One benchmark query: a scene, a start and a goal (7 arm joints, rad)."""

    scene: SceneSpec
    q_start: np.ndarray
    q_goal: np.ndarray
    # Where the goal puts the TCP, in the world frame, m.
    p_WTcp_goal: np.ndarray
    # The query family: "env<type>" for the env-type sets, else the hard family.
    family: str = ""


def _pose(p, yaw: float = 0.0) -> Transform:
    return Transform(
        translation=np.asarray(p, dtype=float),
        rotation=Rotation(RollPitchYaw(0.0, 0.0, yaw)),
    )


def _board(name: str, size, p_local, X_WS: RigidTransform) -> SceneObject:
    """A fixed box, positioned in the structure frame S (yawed about z)."""
    X_WB = X_WS @ RigidTransform(np.asarray(p_local, dtype=float))
    return SceneObject(
        name=name,
        shape=Box(size=[float(v) for v in size]),
        X_WO=Transform(X_WB),
        fixed=True,
        rgba=[0.55, 0.45, 0.35, 1.0],
    )


def _clutter(rng, scene: SceneSpec, p_center, count: int, spread: float, z0: float):
    """Adds ``count`` small boxes / cylinders on the plane z = z0 around p_center."""
    for i in range(count):
        for _ in range(50):  # Rejection-sample a spot away from the target.
            offset = rng.uniform(-spread, spread, 2)
            if np.linalg.norm(offset) > 0.08:
                break
        xy = np.asarray(p_center[:2]) + offset
        if rng.random() < 0.5:
            size = rng.uniform([0.03, 0.03, 0.05], [0.07, 0.07, 0.16])
            shape, h = Box(size=size.tolist()), size[2]
        else:
            r, h = rng.uniform(0.02, 0.04), rng.uniform(0.06, 0.18)
            shape = Cylinder(radius=float(r), length=float(h))
        scene.obstacles.append(
            SceneObject(
                name=f"obstacle_{i}",
                shape=shape,
                X_WO=_pose([xy[0], xy[1], z0 + h / 2], rng.uniform(-np.pi, np.pi)),
                mass=0.2,
            )
        )


def MakeBenchmarkScene(env_type: int, rng: np.random.Generator) -> SceneSpec:
    """A primitive-only scene of one environment type (1-6), target near the robot."""
    if env_type in (5, 6):  # Shelves and cubbies stand a little further out.
        r, phi = rng.uniform(0.55, 0.72), rng.uniform(-0.45, 0.45)
        x, y = r * np.cos(phi), r * np.sin(phi)
    else:
        x, y = rng.uniform(0.45, 0.65), rng.uniform(-0.25, 0.25)
    # Structures face the robot (open side towards the base), +-20 degrees.
    yaw = float(np.arctan2(y, x) + rng.uniform(-0.35, 0.35))
    X_WS = RigidTransform(RollPitchYaw(0, 0, yaw), [x, y, 0.0])
    scene = SceneSpec(env_type=env_type, seed=int(rng.integers(2**31)))
    target_h = rng.uniform(0.08, 0.14)
    z_base = 0.0
    if env_type == 3:  # One or two tall panels beside the target.
        length, height = rng.uniform(0.25, 0.4), rng.uniform(0.3, 0.5)
        sides = [1.0, -1.0] if rng.random() < 0.5 else [rng.choice([1.0, -1.0])]
        for k, side in enumerate(sides):
            gap = rng.uniform(0.09, 0.14)
            scene.structure.append(
                _board(
                    f"wall_{k}",
                    [length, BOARD, height],
                    [0, side * gap, height / 2],
                    X_WS,
                )
            )
    elif env_type == 4:  # Open-top box around the target, random wall heights.
        half = rng.uniform(0.1, 0.14)
        for k, (px, py, sx, sy) in enumerate(
            [
                (half, 0, BOARD, 2 * half),
                (-half, 0, BOARD, 2 * half),
                (0, half, 2 * half, BOARD),
                (0, -half, 2 * half, BOARD),
            ]
        ):
            h = rng.uniform(0.08, 0.2)
            scene.structure.append(
                _board(f"box_wall_{k}", [sx, sy, h], [px, py, h / 2], X_WS)
            )
    elif env_type in (5, 6):  # Shelf / cubby: the target stands on a raised board.
        z_base = rng.uniform(0.1, 0.25)
        depth, width = rng.uniform(0.25, 0.32), rng.uniform(0.3, 0.45)
        headroom = target_h + rng.uniform(0.14, 0.2)
        x_back = depth / 2  # The opening is at -depth/2 (towards the robot).
        X_WS = X_WS @ RigidTransform([depth / 2 - 0.08, 0.0, 0.0])
        parts = [
            ("shelf_board", [depth, width, BOARD], [0, 0, z_base - BOARD / 2]),
            ("shelf_top", [depth, width, BOARD], [0, 0, z_base + headroom + BOARD / 2]),
        ]
        if z_base > BOARD:  # Legs under the board.
            parts.append(
                (
                    "shelf_support",
                    [depth, BOARD, z_base - BOARD],
                    [0, 0, (z_base - BOARD) / 2],
                )
            )
        if env_type == 6:
            h = headroom + 2 * BOARD
            zc = z_base - BOARD + h / 2
            parts += [
                ("cubby_back", [BOARD, width, h], [x_back + BOARD / 2, 0, zc]),
                ("cubby_left", [depth, BOARD, h], [0, width / 2 + BOARD / 2, zc]),
                ("cubby_right", [depth, BOARD, h], [0, -width / 2 - BOARD / 2, zc]),
            ]
        for name, size, p in parts:
            scene.structure.append(_board(name, size, p, X_WS))
        p_target = X_WS @ np.array([-depth / 2 + 0.08, 0, 0])
        x, y = p_target[0], p_target[1]
    scene.target = SceneObject(
        name="target",
        shape=Box(size=[0.05, 0.05, float(target_h)]),
        X_WO=_pose([x, y, z_base + target_h / 2], yaw),
        mass=0.2,
        rgba=[0.2, 0.8, 0.2, 1.0],
    )
    counts = {1: (1, 3), 2: (4, 10), 3: (1, 3), 4: (0, 2), 5: (0, 2), 6: (0, 1)}
    lo, hi = counts[env_type]
    spread = {1: 0.3, 2: 0.15, 3: 0.2, 4: 0.06, 5: 0.1, 6: 0.06}[env_type]
    if env_type in (5, 6):
        # Clutter beside the target on the board, in the structure's frame.
        _clutter(rng, scene, [x, y], int(rng.integers(lo, hi + 1)), spread, z_base)
    else:
        _clutter(rng, scene, [x, y], int(rng.integers(lo, hi + 1)), spread, 0.0)
    scene.obstacles = [o for o in scene.obstacles if _clear_of_structure(o, scene)]
    scene.validate()
    return scene


def GeneratedScene(env_type: int, rng: np.random.Generator) -> SceneSpec | None:
    """A scene from the project's generator (scenes/generator.py), seed from rng.

    Returns None (the caller draws another) when the generator gives up or rejects a
    library mesh.
    """
    seed = int(rng.integers(2**16))
    try:
        return generate_scene(env_type=env_type, seed=seed)
    except SceneSpecError as e:  # GenerationError, MeshError, DecompositionError.
        warnings.warn(f"generator, env type {env_type}, seed {seed}: {e}", stacklevel=2)
        return None


def _clear_of_structure(obj: SceneObject, scene: SceneSpec) -> bool:
    """Crude xy separation of clutter from the target and structure boards."""
    p = np.asarray(obj.X_WO.translation, dtype=float)
    if np.linalg.norm(p[:2] - np.asarray(scene.target.X_WO.translation)[:2]) < 0.08:
        return False
    for board in scene.structure:
        X_WB = board.X_WO.GetDeterministicValue()
        p_B = X_WB.inverse() @ p
        half = np.asarray(board.shape.size) / 2 + 0.05
        if np.all(np.abs(p_B) < half):
            return False
    return True


# Structure parts whose x axis points into a shelf or cubby (the generator's and ours).
_OPENING_PARTS = ("shelf_board", "shelf_top", "cubby_top", "cubby_back")


def _approach(scene: SceneSpec) -> np.ndarray:
    """Unit direction the hand travels towards the target (world frame).

    Into a shelf or cubby along its structure frame's x axis (horizontal), else down.
    """
    for part in scene.structure:
        if part.name in _OPENING_PARTS:
            x = part.X_WO.GetDeterministicValue().rotation().matrix()[:, 0]
            x = np.array([x[0], x[1], 0.0])
            return x / np.linalg.norm(x)
    return np.array([0.0, 0.0, -1.0])


def _target_box(obj: SceneObject) -> tuple[np.ndarray, float]:
    """Centre (world) and half height of an object's axis-aligned bounding box, m."""
    X_WO = obj.X_WO.GetDeterministicValue()
    shape = obj.shape
    if isinstance(shape, Box):
        half = np.asarray(shape.size, dtype=float) / 2
        corners = np.array(np.meshgrid(*[[-1, 1]] * 3)).reshape(3, -1).T * half
    elif isinstance(shape, Cylinder):
        r, h = shape.radius, shape.length / 2
        corners = np.array(np.meshgrid([-r, r], [-r, r], [-h, h])).reshape(3, -1).T
    elif isinstance(shape, Sphere):
        corners = np.array(np.meshgrid(*[[-1, 1]] * 3)).reshape(3, -1).T * shape.radius
    else:  # A mesh: its vertices.
        corners = trimesh.load(shape.path, force="mesh").vertices * mesh_scale(shape)
    points_W = X_WO @ np.asarray(corners, dtype=float).T
    lo, hi = points_W.min(axis=1), points_W.max(axis=1)
    return (lo + hi) / 2, (hi[2] - lo[2]) / 2


def SolvePregraspIk(
    *,
    scene: SceneSpec,
    checker: PandaCollisionChecker,
    rng: np.random.Generator,
    tries: int = 20,
    approach: np.ndarray | None = None,
    back: tuple[float, float] = (0.06, 0.12),
    max_tilt_deg: float = 15.0,
) -> tuple[np.ndarray, np.ndarray] | None:
    """A collision-free configuration with the TCP near the target, hand facing it.

    The TCP goes ``back`` (6-12 cm) from the target's centre along the approach
    (above its top, or in front of it in shelves and cubbies), the hand's z axis
    within ``max_tilt_deg`` of the approach direction, the wrist at a random roll.

    Args:
        approach: Unit direction of the hand's travel (world); default: into the
            scene's shelf or cubby, else down.

    Returns:
        (q (7,), p_WTcp (3,)), or None when no try gave a free solution.
    """
    diagram, panda = MakePlanningDiagram(scene=None)
    plant = diagram.plant()
    context = plant.CreateDefaultContext()
    arm = arm_joint_indices(plant, panda.instance)
    fingers = [
        plant.GetJointByName(n, panda.instance).position_start() for n in FINGER_JOINTS
    ]
    tcp = plant.GetFrameByName("panda_tcp", panda.instance)
    hand = plant.GetFrameByName("panda_hand", panda.instance)
    p_WT, half_height = _target_box(scene.require_target("a pre-grasp goal"))
    approach = _approach(scene) if approach is None else np.asarray(approach)
    # From above, the hand stops above the target's top; from the side, its centre.
    top = half_height if approach[2] < -0.5 else 0.0
    for _ in range(tries):
        distance = rng.uniform(*back) + top
        p_goal = p_WT - distance * approach
        ik = InverseKinematics(plant, context)
        ik.AddPositionConstraint(
            tcp, np.zeros(3), plant.world_frame(), p_goal - 0.01, p_goal + 0.01
        )
        ik.AddAngleBetweenVectorsConstraint(
            hand,
            np.array([0.0, 0.0, 1.0]),
            plant.world_frame(),
            approach,
            0.0,
            np.deg2rad(max_tilt_deg),
        )
        prog = ik.get_mutable_prog()
        q = ik.q()
        for i in fingers:
            prog.AddBoundingBoxConstraint(FINGER_MAX, FINGER_MAX, q[i])
        guess = np.zeros(plant.num_positions())
        guess[arm] = Q_HOME + rng.normal(0.0, 0.5, 7)
        guess[arm[0]] = np.arctan2(p_goal[1], p_goal[0]) + rng.normal(0.0, 0.3)
        guess[fingers] = FINGER_MAX
        # A random wrist roll about the approach.
        guess[arm[6]] = rng.uniform(-2.5, 2.5)
        # Prefer solutions near the guess's arm posture (as a start-configuration
        # optimiser would), not far-off IK branches.
        prog.AddQuadraticErrorCost(0.1 * np.eye(7), guess[arm], q[arm])
        prog.SetInitialGuess(q, guess)
        result = Solve(prog)
        if not result.is_success():
            continue
        q_arm = result.GetSolution(q)[arm]
        if checker.in_limits(q_arm) and checker.check_config(q_arm):
            return q_arm, p_goal
    return None


def MakeReachingQueries(
    *,
    env_types=(1, 2, 3, 4, 5, 6),
    scenes_per_type: int,
    goals_per_scene: int,
    rng: np.random.Generator,
    make_checker,
    make_scene=None,
) -> list[tuple[PandaCollisionChecker, list[ReachingQuery]]]:
    """Scenes with their checkers and queries; scenes without a free goal are redrawn.

    Args:
        make_checker: scene -> PandaCollisionChecker (the benchmark's settings).
        make_scene: (env_type, rng) -> SceneSpec or None (draw again);
            MakeBenchmarkScene by default, GeneratedScene for the scene generator.
    """
    make_scene = make_scene or MakeBenchmarkScene
    out = []
    for env_type in env_types:
        made = 0
        for _ in range(10 * scenes_per_type):
            if made == scenes_per_type:
                break
            scene = make_scene(env_type, rng)
            if scene is None:
                continue
            checker = make_checker(scene)
            if not checker.check_config(Q_HOME):
                continue
            queries = []
            for _ in range(goals_per_scene):
                goal = SolvePregraspIk(scene=scene, checker=checker, rng=rng)
                if goal is not None:
                    queries.append(
                        ReachingQuery(scene, Q_HOME.copy(), goal[0], goal[1])
                    )
            if len(queries) == goals_per_scene:
                out.append((checker, queries))
                made += 1
    return out
