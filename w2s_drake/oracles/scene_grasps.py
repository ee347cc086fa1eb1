"""Grasps and starts for the oracle check of a generated scene, where a structure
(a wall, a box, a shelf, a cubby) or clutter may leave only some ways in.

The open-scene episodes choose among grasps from above (episode_setup.world_grasps);
in a shelf or a cubby those are blocked and the way in is through the open side. Here
every annotated grasp counts (and each turned by ``ROLL_OFFSETS`` about its contact
line) whose approach comes from above down to horizontal, from any side
(``MAX_APPROACH_RISE``), and it is kept when the open hand, at the grasp, swept back
to the pre-grasp and lifted as the skill lifts, clears every surface of the scene but
the target's (``scene_grasp_candidates``). The survivors are ordered by a cost
(``scene_grasp_cost``), and a start is then looked for behind each grasp's pre-grasp
(``scene_start``), on a straight hand path clear of the scene, with the arm checked
along the oracle's kinematic dry run (``ArmClearance``). ``grasp_oracle_completes``
(grasp_episode.py) puts these steps together.

Geometry is checked on points: the surfaces of the structure, the obstacles, the
container and the table near the target, sampled every ``SURFACE_SPACING``, against
the hand's boxes (grasp_annotations.hand_hits_points) grown by a margin. It is a
cheap filter; the arm's collision-free IK, the physics validation and the oracle run
in the station decide.
"""

import collections
import dataclasses as dc
import itertools

import numpy as np
import trimesh
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix
from scipy.spatial import cKDTree

from w2s_drake.oracles.episode_setup import oracle_reaches, start_ik
from w2s_drake.oracles.grasp_annotations import (
    Grasp,
    GraspSamplerConfig,
    hand_clears_object,
    hand_hits_points,
)
from w2s_drake.oracles.grasp_validation import PREGRASP
from w2s_drake.oracles.waypoint_oracle import (
    COM_M,
    TRAVEL_M,
    OracleConfig,
    WaypointOracle,
    grasp_waypoints,
)
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig, prepare_mesh_shape
from w2s_drake.scenes.placement import collision_points
from w2s_drake.skills.start_pose import approach_start_pose, camera_sees

# Approaches may point up by this much at most (from above down to horizontal, and
# a little beyond, for a target on a low shelf board seen from above it).
MAX_APPROACH_RISE = np.deg2rad(10.0)
# Spacing of the surface points the hand is checked against, m.
SURFACE_SPACING = 0.008
# Clearance between the open hand and any surface but the target's, m.
HAND_MARGIN = 0.004
# The annotations' approaches are 45 degrees apart about each contact line; in the
# scene each is also tried turned about that line by these angles (rad), so that a
# way in between two annotated ones (under a low board) is not missed.
ROLL_OFFSETS = np.deg2rad([0.0, -15.0, 15.0])
# Only surfaces within this distance of the target matter, m.
NEAR = 0.5
# The table top is sampled within this radius of the target, m.
TABLE_RADIUS = 0.35
# The post phase's lift of the hand (skill_execution: 10 cm up along world z), m;
# the grasp succeeds once the object is 5 cm up (station/outcome.py).
LIFT = 0.10
MIN_RISE = 0.05
# Interpolated hand poses checked on the straight path from the start.
PATH_SAMPLES = 12


def _box_surface(size, spacing: float) -> np.ndarray:
    """Points on the six faces of a box of ``size`` centred at its origin."""
    half = np.asarray(size, float) / 2
    faces = []
    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        nu = max(2, int(np.ceil(2 * half[u] / spacing)) + 1)
        nv = max(2, int(np.ceil(2 * half[v] / spacing)) + 1)
        gu, gv = np.meshgrid(
            np.linspace(-half[u], half[u], nu), np.linspace(-half[v], half[v], nv)
        )
        for sign in (-1.0, 1.0):
            face = np.zeros((gu.size, 3))
            face[:, u], face[:, v] = gu.ravel(), gv.ravel()
            face[:, axis] = sign * half[axis]
            faces.append(face)
    return np.vstack(faces)


def _mesh_surface(mesh: trimesh.Trimesh, spacing: float) -> np.ndarray:
    """Points on a mesh's surface, about one per spacing^2 (deterministic)."""
    count = int(np.clip(mesh.area / spacing**2, 50, 20000))
    points, _ = trimesh.sample.sample_surface(mesh, count, seed=0)
    return np.vstack([points, mesh.vertices])


def target_surface_points(mesh: trimesh.Trimesh, count: int = 3000) -> np.ndarray:
    """Points on the target's mesh in its frame O, as the grasp sampler checks the
    hand against (deterministic)."""
    return trimesh.sample.sample_surface(mesh, count, seed=0)[0]


def object_surface_points(
    obj: sp.SceneObject,
    decomposition: DecompositionConfig | None = None,
    spacing: float = SURFACE_SPACING,
) -> np.ndarray:
    """Points (N x 3, world) on the collision surface of a scene object."""
    shape = obj.shape
    if isinstance(shape, sp.Box):
        points_O = _box_surface(shape.size, spacing)
    elif isinstance(shape, sp.Cylinder):
        mesh = trimesh.creation.cylinder(radius=shape.radius, height=shape.length)
        points_O = _mesh_surface(mesh, spacing)
    elif isinstance(shape, sp.Sphere):
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=shape.radius)
        points_O = _mesh_surface(mesh, spacing)
    else:
        prepared = prepare_mesh_shape(shape, config=decomposition)
        pieces = [trimesh.load(p, force="mesh") for p in prepared.piece_paths]
        points_O = np.vstack([_mesh_surface(p, spacing) for p in pieces])
    X_WO = obj.X_WO.GetDeterministicValue()
    return (X_WO @ points_O.T).T


def scene_surface_points(
    scene: sp.SceneSpec,
    decomposition: DecompositionConfig | None = None,
    spacing: float = SURFACE_SPACING,
) -> "ScenePoints":
    """Points on everything near the payload (the target, or a place scene's
    container) that the hand must not touch: the structure, the obstacles, the
    container, the table top (the held object of a place scene is left out)."""
    payload = scene.container if scene.task == "place" else scene.target
    p_WT = payload.X_WO.GetDeterministicValue().translation()
    others = [*scene.structure, *scene.obstacles]
    if scene.container is not None:
        others.append(scene.container)
    clouds = [object_surface_points(o, decomposition, spacing) for o in others]
    n = int(2 * TABLE_RADIUS / spacing) + 1
    gx, gy = np.meshgrid(
        np.linspace(-TABLE_RADIUS, TABLE_RADIUS, n),
        np.linspace(-TABLE_RADIUS, TABLE_RADIUS, n),
    )
    table = np.column_stack(
        [gx.ravel() + p_WT[0], gy.ravel() + p_WT[1], np.zeros(gx.size)]
    )
    clouds.append(table[np.hypot(gx.ravel(), gy.ravel()) <= TABLE_RADIUS])
    points = np.vstack(clouds)
    return ScenePoints(points[np.linalg.norm(points - p_WT, axis=1) <= NEAR])


# The wrist camera's housing on the hand, beside the palm on +x of G (panda.urdf:
# a 2.5 x 9 x 2.5 cm box 5.5 cm off the hand's axis): centre and half extents in G.
_CAMERA_CENTER = np.array([0.055, 0.0, 0.035 - 0.1034])
_CAMERA_HALF = np.array([0.0125, 0.045, 0.0125])


# Every point of the open hand (camera housing included) is within this distance
# of the TCP, before any sweep, m.
HAND_REACH = 0.2


class ScenePoints:
    """Surface points (N x 3, world) with a k-d tree, so that a hand check only
    looks at those near the hand."""

    def __init__(self, points_W: np.ndarray):
        self.points = np.asarray(points_W, float).reshape(-1, 3)
        self._tree = cKDTree(self.points) if len(self.points) else None

    def near(self, p_W: np.ndarray, radius: float) -> np.ndarray:
        """The points within ``radius`` of p_W."""
        if self._tree is None:
            return self.points
        return self.points[self._tree.query_ball_point(p_W, radius)]

    def clear_of(self, p_W: np.ndarray, margin: float) -> bool:
        """True if none of these points is within ``margin`` of any of p_W (N x 3)."""
        if self._tree is None:
            return True
        distance, _ = self._tree.query(p_W, distance_upper_bound=margin)
        return bool(np.all(np.isinf(distance)))


def hand_clear(
    points_W: "np.ndarray | ScenePoints",
    X_WG: RigidTransform,
    *,
    width: float = 2 * panda.FINGER_MAX,
    sweep: float = 0.0,
    margin: float = HAND_MARGIN,
) -> bool:
    """True if no point lies in the hand (open to ``width``, its camera housing
    included) at TCP pose X_WG, swept back by ``sweep`` along its approach, grown
    by ``margin``."""
    if isinstance(points_W, ScenePoints):
        points_W = points_W.near(X_WG.translation(), HAND_REACH + sweep + margin)
    points_G = (X_WG.inverse() @ points_W.T).T
    if hand_hits_points(points_G, width, sweep=sweep, margin=margin):
        return False
    lo = _CAMERA_CENTER - _CAMERA_HALF - margin - [0.0, 0.0, sweep]
    hi = _CAMERA_CENTER + _CAMERA_HALF + margin
    return not np.all((points_G >= lo) & (points_G <= hi), axis=1).any()


@dc.dataclass(frozen=True)
class SceneGrasp:
    """A candidate grasp in a scene: its key (annotation, turn, ordering), its TCP
    pose in the world, and the contact width of its annotation, m."""

    key: str
    X_WG: RigidTransform
    width: float


def scene_grasp_candidates(
    grasps: list[Grasp],
    X_WO: RigidTransform,
    points_W: np.ndarray,
    target_points_O: np.ndarray,
    *,
    pregrasp: float,
) -> list["SceneGrasp"]:
    """The grasps whose approach comes from above down to horizontal
    (rising at most MAX_APPROACH_RISE) with the open hand clear of ``points_W`` at
    the grasp and back along the approach to the pre-grasp.

    Each annotation i is tried as annotated and turned about its contact line by
    ROLL_OFFSETS (those clear of the target's own surface points
    ``target_points_O``, as the annotations are), in both finger orderings (they
    reach differently); the key names all three: ``"i"``, ``"i+15"``, ``"i-15f"``.
    """
    out = []
    flip = RigidTransform(RotationMatrix.MakeZRotation(np.pi))
    sampler = GraspSamplerConfig()
    for i, grasp in enumerate(grasps):
        X_OG0 = RigidTransform(grasp.pose())
        for offset in ROLL_OFFSETS:
            X_OG = X_OG0 @ RigidTransform(RotationMatrix.MakeYRotation(offset))
            X_WG = X_WO @ X_OG
            if X_WG.rotation().matrix()[:, 2][2] > np.sin(MAX_APPROACH_RISE):
                continue
            if offset != 0.0:
                points_G = (X_OG.inverse() @ target_points_O.T).T
                if not hand_clears_object(points_G, grasp.width, sampler):
                    continue
            # The two orderings share the hand's swept volume (symmetric in y, but
            # for the camera housing on +x, which flips).
            if not hand_clear(points_W, X_WG, sweep=pregrasp) and not hand_clear(
                points_W, X_WG @ flip, sweep=pregrasp
            ):
                continue
            key = f"{i}{round(np.degrees(offset)):+d}" if offset else f"{i}"
            for suffix, X in (("", X_WG), ("f", X_WG @ flip)):
                if _clear_in_and_up(points_W, X, pregrasp):
                    out.append(SceneGrasp(key + suffix, X, grasp.width))
    return out


def _clear_in_and_up(points_W, X_WG: RigidTransform, pregrasp: float) -> bool:
    """The hand clears the scene on its way in from the pre-grasp and when lifted
    by LIFT after the grasp (checked at half and the whole lift)."""
    if not hand_clear(points_W, X_WG, sweep=pregrasp):
        return False
    return all(
        hand_clear(points_W, RigidTransform([0.0, 0.0, dz]) @ X_WG)
        for dz in (LIFT / 2, LIFT)
    )


def scene_grasp_cost(
    X_WG: RigidTransform, *, p_WCom: np.ndarray, X_WNominal: RigidTransform
) -> float:
    """The oracle's cost of a grasp in a scene: as order_grasps (2 cm from the centre
    of mass = 1 rad of rotation from the nominal pose = 10 cm of travel from it), plus
    up to 2 for an approach that points back towards the robot (its horizontal part
    against the bearing of the target from the base), which the arm reaches badly."""
    p_WG = X_WG.translation()
    off_centre = float(np.linalg.norm(p_WG - p_WCom)) / COM_M
    turn = (X_WNominal.rotation().inverse() @ X_WG.rotation()).ToAngleAxis().angle()
    travel = float(np.linalg.norm(p_WG - X_WNominal.translation())) / TRAVEL_M
    z_xy = X_WG.rotation().matrix()[:, 2][:2]
    bearing = p_WCom[:2] / max(float(np.linalg.norm(p_WCom[:2])), 1e-9)
    facing = float(np.linalg.norm(z_xy) - z_xy @ bearing)
    return off_centre + turn + travel + facing


def order_scene_grasps(candidates, *, p_WCom, X_WNominal) -> list[SceneGrasp]:
    """SceneGrasp ``candidates`` by increasing scene_grasp_cost."""
    return sorted(
        candidates,
        key=lambda c: scene_grasp_cost(c.X_WG, p_WCom=p_WCom, X_WNominal=X_WNominal),
    )


def path_clear(
    points_W: np.ndarray,
    X_WStart: RigidTransform,
    X_WPre: RigidTransform,
    *,
    margin: float = HAND_MARGIN,
) -> bool:
    """True if the open hand clears ``points_W`` at PATH_SAMPLES poses on the
    straight path from X_WStart to the pre-grasp X_WPre (positions interpolated
    linearly, rotations along the geodesic), as the oracle moves."""
    R0 = X_WStart.rotation()
    R_delta = (R0.inverse() @ X_WPre.rotation()).ToAngleAxis()
    p0, p1 = X_WStart.translation(), X_WPre.translation()
    for s in np.linspace(0.0, 1.0, PATH_SAMPLES):
        R = R0 @ RotationMatrix(AngleAxis(s * R_delta.angle(), R_delta.axis()))
        X = RigidTransform(R, (1 - s) * p0 + s * p1)
        if not hand_clear(points_W, X, margin=margin):
            return False
    return True


def scene_start_poses(
    rng: np.random.Generator,
    X_WG: RigidTransform,
    points_W: np.ndarray,
    p_WT: np.ndarray,
    *,
    pregrasp: float,
    tries: int,
):
    """Yields up to ``tries`` start poses from approach_start_pose for grasp X_WG
    that see the target's centre p_WT in the central wrist image and whose straight
    hand path to the pre-grasp clears the scene's points (the arm is left to IK)."""
    X_WPre = X_WG @ RigidTransform([0.0, 0.0, -pregrasp])
    for _ in range(tries):
        X_WE = approach_start_pose(rng, X_WG, pregrasp)
        if not camera_sees(X_WE, p_WT):
            continue
        if not hand_clear(points_W, X_WE, margin=0.01):
            continue
        if path_clear(points_W, X_WE, X_WPre):
            yield X_WE


@dc.dataclass(frozen=True)
class SceneCheckConfig:
    """Budgets of the grasp oracle's check of a scene (grasp_oracle_completes).

    Grasps are tried in order of cost; each is searched for a start (cheap checks,
    then at most ``max_start_iks`` IK solves), then validated in physics, then run.
    """

    # Grasps searched for a start with IK, at most (those with no start pose that
    # passes the cheap checks do not count).
    max_grasps: int = 16
    # Start poses drawn per grasp, and of those, IK solves (with collisions) at most.
    start_draws: int = 40
    max_start_iks: int = 4
    # Physics validations (reach, close, lift, shake) per scene, at most.
    max_validations: int = 6
    # Oracle runs in the scene, at most.
    max_oracle_runs: int = 3
    # Every how many steps of the dry run the arm is checked for collisions.
    path_stride: int = 3


class ArmClearance:
    """Whether the Panda at given joint angles (fingers open) stays clear of a
    scene: any robot geometry within ``margin`` of anything but the target (or of
    itself, beyond the model's filters) is a collision.

    Args:
        robot: A RobotDiagram of the Panda in the scene (MakeRobotDiagram with
            static objects).
        model: The Panda in it.
        target: The name of the object the hand may touch.
    """

    def __init__(self, robot, model, target: str):
        self._plant = plant = robot.plant()
        self._context = robot.CreateDefaultContext()
        self._plant_context = plant.GetMyMutableContextFromRoot(self._context)
        self._arm = panda.arm_joint_indices(plant, model.instance)
        q = plant.GetPositions(self._plant_context)
        for name in panda.FINGER_JOINTS:
            joint = plant.GetJointByName(name, model.instance)
            q[joint.position_start()] = panda.FINGER_MAX
        plant.SetPositions(self._plant_context, q)
        body = plant.GetBodyByName(target, plant.GetModelInstanceByName(target))
        self._target = set(plant.GetCollisionGeometriesForBody(body))

    def clear(self, q: np.ndarray, margin: float = 0.0) -> bool:
        """True if no robot geometry is within ``margin`` (m) of the scene but the
        target, at arm joint angles q."""
        positions = self._plant.GetPositions(self._plant_context)
        positions[self._arm] = q
        self._plant.SetPositions(self._plant_context, positions)
        query = self._plant.get_geometry_query_input_port().Eval(self._plant_context)
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(margin):
            if pair.id_A not in self._target and pair.id_B not in self._target:
                return False
        return True


def scene_start(
    rng: np.random.Generator,
    robot,
    model,
    grasp: "SceneGrasp",
    points_W: np.ndarray,
    p_WT: np.ndarray,
    *,
    clearance: ArmClearance,
    diff_ik,
    config: OracleConfig,
    check: SceneCheckConfig,
    failures: collections.Counter | None = None,
) -> tuple[np.ndarray | None, bool]:
    """(q, searched): the joint angles of a start behind ``grasp``
    (scene_start_poses): IK (without collisions, then the arm checked 1 cm clear of
    the scene), from which the oracle's kinematic dry run gets to the grasp 0.1 rad
    inside the joint limits and lifts it LIFT, the arm clear of everything but the
    target all the way; None if no draw gives one. ``searched`` is False when no
    drawn pose passed the cheap checks (no IK was tried). ``failures`` counts why
    draws were dropped."""
    failures = failures if failures is not None else collections.Counter()
    X_WG = grasp.X_WG
    policy = WaypointOracle(grasp_waypoints(X_WG, PREGRASP), config)
    # The post phase lifts the hand 10 cm: the arm must clear the scene up there.
    lift = WaypointOracle([RigidTransform([0.0, 0.0, LIFT]) @ X_WG], config)
    poses = scene_start_poses(
        rng, X_WG, points_W, p_WT, pregrasp=PREGRASP, tries=check.start_draws
    )
    poses = list(itertools.islice(poses, check.max_start_iks))
    if not poses:
        failures["no start pose sees the target on a clear hand path"] += 1
        return None, False
    for X_WE in poses:
        q = start_ik(robot, model, X_WE)
        if q is None:
            failures["no IK solution at the start"] += 1
            continue
        if not clearance.clear(q, margin=0.01):
            failures["the arm at the start is in collision"] += 1
            continue
        path: list[np.ndarray] = []
        if not oracle_reaches(diff_ik, policy, q, limit_margin=0.1, path=path):
            failures["the approach runs into a joint limit"] += 1
            continue
        if not oracle_reaches(diff_ik, lift, path[-1], path=path):
            failures["the lift runs into a joint limit"] += 1
            continue
        if all(clearance.clear(p) for p in path[:: check.path_stride]):
            return q, True
        failures["the arm collides on the way in or up"] += 1
    return None, True


def headroom(target_points_W: np.ndarray, points_W: "np.ndarray | ScenePoints"):
    """How far the target can rise before its top meets a surface above its
    footprint (m; inf with nothing above)."""
    if isinstance(points_W, ScenePoints):
        points_W = points_W.points
    lo, hi = target_points_W[:, :2].min(axis=0), target_points_W[:, :2].max(axis=0)
    top = target_points_W[:, 2].max()
    xy = points_W[:, :2]
    above = points_W[np.all((xy >= lo) & (xy <= hi), axis=1) & (points_W[:, 2] > top)]
    return float(above[:, 2].min() - top) if len(above) else float("inf")


def support_scene(
    scene: sp.SceneSpec, decomposition: DecompositionConfig | None = None
) -> sp.SceneSpec:
    """The scene with the target and the structure parts it stands on only: where
    a grasp is validated in physics (the shake tests the grip, not the scene; the
    oracle run in the whole scene tests the way in and out)."""
    X_WO = scene.target.X_WO.GetDeterministicValue()
    points_O = collision_points(scene.target.shape, decomposition)
    bottom = float((X_WO @ points_O.T)[2].min())
    p_WO = X_WO.translation()
    supports = []
    for part in scene.structure:
        if not isinstance(part.shape, sp.Box):
            continue
        X_WP = part.X_WO.GetDeterministicValue()
        half = np.asarray(part.shape.size) / 2
        p_PO = X_WP.inverse() @ p_WO
        top = X_WP.translation()[2] + half[2]
        if abs(top - bottom) < 0.01 and np.all(np.abs(p_PO[:2]) <= half[:2]):
            supports.append(part)
    return dc.replace(
        scene, obstacles=[], structure=supports, container=None, env_type=0
    )
