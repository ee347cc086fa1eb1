"""The scene generator's oracle check for a place scene of any env type:
``place_oracle_completes``, the place counterpart of grasp_oracle_completes.

A generated place scene has the container in the structure and the held object
waiting on the table beside the robot (generator._staging_region). The check puts
the held object into the hand at one of its physics-validated grasps from above (as
the open place episodes hold it) and looks for a way to carry it in through the
structure's open side, in this order; its OracleVerdict names the step that failed:

1. **held grasps**: the held object's annotated grasps within 30 degrees of straight
   down in its upright resting pose (the open episodes' choice, so the object hangs
   below the hand). None: ``no grasp of the held object from above``. The
   generator asks this of a library object when it draws it
   (``place_oracle_completes.held_object_ok``, held_from_above.py) and redraws it.
2. **release poses through the open side**: hand orientations as the open place
   start draws them (the wrist camera looking at the container from an elevation,
   an azimuth about the robot's side and a roll: RELEASE_ELEVATIONS,
   RELEASE_AZIMUTHS, RELEASE_ROLLS), down to nearly horizontal for shelves and
   cubbies; for each held grasp and orientation, the place oracle's waypoints
   (above the container's cavity centre, down to the release: place_episode) and
   the retreat, with the hand (closed on the object, then open) and the held object
   clear of every surface but its own (structure, obstacles, container, table) at
   the release, above the container, on the way down, swept back from above by
   the least start distance, and on the retreat. None: ``no release pose through
   the open side``.
3. **order**: the open episodes' orientations first (elevations 35-80 degrees),
   then by the elevation's shortfall below them, the azimuth's offset and the roll;
   step 2 checks each only when the search reaches it (release_candidates is lazy).
4. **start**: up to ``start_draws`` poses from start_pose.approach_start_pose
   behind the pose above the container (tilted up to 25 degrees, 4-20 cm back,
   twisted up to 20 degrees), with the oracle's waypoints recomputed from the
   start's own orientation (the oracle keeps it), the container's cavity centre at
   the rim in the wrist image, the hand and the held object clear at the start, on
   the straight path to above the container and at every waypoint; for at most
   ``max_start_iks`` of them, IK, the arm 1 cm clear of the scene, a kinematic dry
   run to the release and of the retreat 0.1 rad inside the joint limits with the
   arm clear at every third step. None: ``no reachable start behind any release
   pose (mostly: <why>)``.
5. **physics validation** of the held grasp (reach, close, lift, shake and the
   closed-loop grasp oracle, on the held object alone on the table: the open
   episodes' validation), its verdicts cached per object and that scene
   (GraspValidityCache with ``scene``); ``max_validations`` examined at most,
   cached or not, and a grasp found invalid is not searched for a start again
   (HeldGraspSearch), so a warm cache changes nothing but the time. None valid:
   ``none of N held grasps with a start survived physics validation``.
6. **the run**: the oracle from that start, the object in the hand, in the whole
   scene, judged as a place episode (DESIGN §5); ``max_oracle_runs`` at most, then
   ``the oracle run failed (Nx): <why>``.

Budgets are the grasp check's SceneCheckConfig (``max_grasps`` counts release
candidates searched for a start); the check is deterministic in the scene.
"""

import collections
import copy
import dataclasses as dc
import itertools
from collections.abc import Callable, Iterator

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from w2s_drake.datasets.episode import EpisodeSpec
from w2s_drake.oracles.episode_setup import (
    RolloutConfig,
    oracle_diff_ik,
    oracle_reaches,
    start_ik,
    target_mesh,
    world_grasps,
)
from w2s_drake.oracles.grasp_annotations import load_or_sample_grasps
from w2s_drake.oracles.grasp_validation import GraspValidityCache, grasp_verdicts
from w2s_drake.oracles.held_from_above import held_object_ok
from w2s_drake.oracles.oracle_start import HeldInHand, OracleStart
from w2s_drake.oracles.place_episode import (
    HELD_GRASP_TILT,
    clear_width,
    container_geometry,
    execute_place_episode,
    held_in_hand,
    place_oracle_waypoints,
)
from w2s_drake.oracles.scene_grasps import (
    PATH_SAMPLES,
    SURFACE_SPACING,
    ArmClearance,
    SceneCheckConfig,
    ScenePoints,
    hand_clear,
    object_surface_points,
    scene_surface_points,
)
from w2s_drake.oracles.waypoint_oracle import WaypointOracle
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.scenes.generator import OracleVerdict, generate_scene
from w2s_drake.scenes.mesh import mesh_hash
from w2s_drake.scenes.scene_models import find_interpenetrations
from w2s_drake.skills.start_pose import (
    APPROACH_BACKOFF,
    START_ELEVATION,
    X_TcpCamera,
    approach_start_pose,
    camera_sees,
)
from w2s_drake.station.station import MakeRobotDiagram, SetPandaPositions

# Release orientations tried (step 2): the wrist camera's elevation above the
# container (deg; the open starts draw 35-80, START_ELEVATION), its azimuth about
# the robot's side of the container (rad off the bearing), its roll (rad).
RELEASE_ELEVATIONS = (80.0, 65.0, 50.0, 35.0, 22.0, 10.0)
RELEASE_AZIMUTHS = (0.0, -0.45, 0.45, -0.9, 0.9)
RELEASE_ROLLS = (0.0, -0.5, 0.5)
# Clearance of the held object from every surface but its own, m: the surface
# points are SURFACE_SPACING apart, so a point-to-point distance under this one
# may be a touch.
HELD_MARGIN = 0.75 * SURFACE_SPACING
# The place skill's post phase retreats the open hand 10 cm up (skill_execution).
RETREAT = 0.10
# Interpolated poses checked on the way down into the container.
DOWN_SAMPLES = 5


@dc.dataclass(frozen=True)
class HeldObject:
    """The held object in the hand: its grasp key, X_GO, the hand's width closed on
    it (m), its surface points in O."""

    key: int
    X_GO: RigidTransform
    width: float
    points_O: np.ndarray


def carry_clear(points: ScenePoints, X_WE: RigidTransform, held: HeldObject) -> bool:
    """The hand closed on the held object, and the object, clear of the scene's
    points with the TCP at X_WE."""
    if not hand_clear(points, X_WE, width=held.width):
        return False
    X_WO = X_WE @ held.X_GO
    return points.clear_of((X_WO @ held.points_O.T).T, HELD_MARGIN)


def _interpolate(X0: RigidTransform, X1: RigidTransform, n: int):
    R0 = X0.rotation()
    delta = (R0.inverse() @ X1.rotation()).ToAngleAxis()
    for s in np.linspace(0.0, 1.0, n):
        R = R0 @ RotationMatrix(AngleAxis(s * delta.angle(), delta.axis()))
        yield RigidTransform(R, (1 - s) * X0.translation() + s * X1.translation())


def release_rotation(p_WK: np.ndarray, elevation, azimuth, roll) -> RotationMatrix:
    """R_WE of a TCP whose wrist camera looks at p_WK from ``elevation`` (deg),
    ``azimuth`` off the robot's side (rad) and rolled by ``roll`` (rad), as
    start_pose.start_pose orients its starts."""
    e = np.deg2rad(elevation)
    a = np.arctan2(p_WK[1], p_WK[0]) + np.pi + azimuth
    direction = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    z = -direction
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    R_WC = RotationMatrix(np.column_stack([x, np.cross(z, x), z]))
    R_WC = R_WC @ RotationMatrix(RollPitchYaw(0.0, 0.0, roll))
    return R_WC @ X_TcpCamera.rotation().inverse()


@dc.dataclass
class Place:
    """What a place in the scene needs: the container at X_WK, its geometry."""

    X_WK: RigidTransform
    geometry: object

    def waypoints(self, R_WE: RotationMatrix, held: HeldObject) -> list:
        """[above, release] for a hand held at R_WE (the oracle keeps it)."""
        X_WE0 = RigidTransform(R_WE, [0.0, 0.0, 0.0])
        return place_oracle_waypoints(
            X_WE0,
            self.X_WK,
            held.X_GO,
            held.points_O,
            self.geometry,
            held.width,
        )


def route_clear(points: ScenePoints, waypoints, held: HeldObject) -> bool:
    """The place route clear of the scene: above the container, down to the release
    (the hand closed on the object), then the open hand there and retreated."""
    above, down = waypoints
    for X in _interpolate(above, down, DOWN_SAMPLES):
        if not carry_clear(points, X, held):
            return False
    return all(
        hand_clear(points, RigidTransform([0.0, 0.0, dz]) @ down)
        for dz in (0.0, RETREAT / 2, RETREAT)
    )


def release_clear(points: ScenePoints, waypoints, held: HeldObject) -> bool:
    """The place route clear (route_clear), and the hand and the held object swept
    back from above the container by the least start distance."""
    if not route_clear(points, waypoints, held):
        return False
    back = APPROACH_BACKOFF[0]
    if not carry_clear(points, waypoints[0] @ RigidTransform([0, 0, -back]), held):
        return False
    return hand_clear(points, waypoints[0], width=held.width, sweep=back)


def release_candidates(
    points: ScenePoints, place: Place, held_objects: list[HeldObject]
) -> Iterator[tuple[float, HeldObject, RotationMatrix]]:
    """(cost, held, R_WE) of the release orientations whose route clears the scene
    and whose hand, swept back from above the container by the least start
    distance, does too (step 2, ordered as step 3).

    Lazy: the cost needs no geometry, so the orientations are ordered first (a
    stable sort, ties in the order of the product) and each is checked only when
    the search asks for the next candidate; the sequence is the one that checking
    them all, then sorting, gives, and a search that stops early checks no more."""
    p_WK = place.X_WK.translation()
    lo = np.rad2deg(START_ELEVATION[0])
    ordered = sorted(
        itertools.product(
            held_objects, RELEASE_ELEVATIONS, RELEASE_AZIMUTHS, RELEASE_ROLLS
        ),
        key=lambda c: np.deg2rad(max(0.0, lo - c[1])) + abs(c[2]) / 2 + abs(c[3]) / 4,
    )
    for held, e, a, r in ordered:
        R_WE = release_rotation(p_WK, e, a, r)
        if not release_clear(points, place.waypoints(R_WE, held), held):
            continue
        cost = np.deg2rad(max(0.0, lo - e)) + abs(a) / 2 + abs(r) / 4
        yield cost, held, R_WE


def held_objects(scene: sp.SceneSpec, decomposition) -> tuple[list, str, object]:
    """The held object's grasps from above in its upright resting pose (step 1), as
    HeldObjects; its library source (or a mesh hash); its mesh."""
    obj = scene.target
    mesh = target_mesh(obj, decomposition)
    source = obj.source or f"mesh_{mesh_hash(mesh)[:16]}"
    grasps = load_or_sample_grasps(
        mesh=mesh, source=source, cache_root=decomposition.cache_root()
    )
    X_WO = obj.X_WO.GetDeterministicValue()
    at_origin = dc.replace(obj, X_WO=Transform())
    points_O = object_surface_points(at_origin, decomposition)
    out = []
    for index, X_WG in world_grasps(grasps, X_WO):
        if X_WG.rotation().col(2)[2] > -np.cos(HELD_GRASP_TILT):
            continue
        X_GO = X_WG.inverse() @ X_WO
        width = clear_width(points_O, X_GO, grasps[index].width)
        out.append(HeldObject(index, X_GO, width, points_O))
    return out, source, [g.width for g in grasps]


def in_hand(scene: sp.SceneSpec, X_WE: RigidTransform, held: HeldObject):
    """A copy of the scene with the held object in the hand, the TCP at X_WE."""
    return held_in_hand(scene, X_WE, held.X_GO)


def held_away(scene: sp.SceneSpec) -> sp.SceneSpec:
    """The scene with the held object far behind the robot (for IK and the arm)."""
    scene = copy.deepcopy(scene)
    scene.target.X_WO = Transform(RigidTransform([-3.0, 0.0, 0.5]))
    return scene


def place_start(
    rng, points, place, held, R_WE, env, check, config, failures, keep=None
):
    """((q0, X_WE0, waypoints), searched) of a start behind the pose above the
    container for release orientation R_WE (step 4; ``env``: robot, model,
    ArmClearance, diff IK); None if no draw gives one. With ``keep``, only start
    poses X_WE0 for which keep(X_WE0) is true are drawn. ``searched`` is False when
    no drawn pose passed the cheap checks."""
    robot, model, clearance, diff_ik = env
    X_WAbove = place.waypoints(R_WE, held)[0]
    # The camera must see the cavity's centre at the rim (its floor may be hidden
    # behind the rim from a low start).
    p_WC = place.X_WK @ np.array([*place.geometry.centre_xy, place.geometry.rim_z])
    poses = []
    for _ in range(check.start_draws):
        X_WE0 = approach_start_pose(rng, X_WAbove, 0.0)
        if keep is not None and not keep(X_WE0):
            continue
        if not camera_sees(X_WE0, p_WC):
            continue
        waypoints = place.waypoints(X_WE0.rotation(), held)
        if not all(
            carry_clear(points, X, held)
            for X in _interpolate(X_WE0, waypoints[0], PATH_SAMPLES)
        ) or not route_clear(points, waypoints, held):
            continue
        poses.append((X_WE0, waypoints))
        if len(poses) >= check.max_start_iks:
            break
    if not poses:
        failures["no start pose sees the container on a clear path"] += 1
        return None, False
    for X_WE0, waypoints in poses:
        q = start_ik(robot, model, X_WE0, gripper_width=held.width)
        if q is None:
            failures["no IK solution at the start"] += 1
            continue
        if not clearance.clear(q, margin=0.01):
            failures["the arm at the start is in collision"] += 1
            continue
        path: list[np.ndarray] = []
        policy = WaypointOracle(waypoints, config.oracle)
        if not oracle_reaches(diff_ik, policy, q, limit_margin=0.1, path=path):
            failures["the carry runs into a joint limit"] += 1
            continue
        retreat = WaypointOracle(
            [RigidTransform([0, 0, RETREAT]) @ waypoints[1]], config.oracle
        )
        if not oracle_reaches(diff_ik, retreat, path[-1], path=path):
            failures["the retreat runs into a joint limit"] += 1
            continue
        if not all(clearance.clear(p) for p in path[:: check.path_stride]):
            failures["the arm collides on the way in or out"] += 1
            continue
        return (q, X_WE0, waypoints), True
    return None, True


@dc.dataclass
class HeldGraspSearch:
    """The held grasps with a start and a valid verdict (steps 4 and 5), in the
    order of the release candidates, and its counts for the verdict's reasons.

    ``find_start(held, R_WE)`` is place_start's ((q0, X_WE0, waypoints) or None,
    searched); ``cache`` the held scene's verdicts (GraspValidityCache with
    ``scene=held_scene``)."""

    find_start: Callable[[HeldObject, RotationMatrix], tuple]
    held_scene: sp.SceneSpec
    widths: list[float]
    cache: GraspValidityCache
    check: SceneCheckConfig
    decomposition: DecompositionConfig | None = None
    # Candidates searched for a start (those that passed the cheap checks), and
    # those with a start.
    searched: int = 0
    with_start: int = 0

    def valid_starts(self, candidates) -> Iterator[tuple[HeldObject, tuple]]:
        """(held, (q0, X_WE0, waypoints)) of the release candidates (cost, held,
        R_WE) whose start search succeeds and whose held grasp is valid.

        Every candidate is searched for a start (at most ``check.max_grasps``
        searched) unless its grasp was found invalid earlier in this search, and
        every one with a start is examined by grasp_verdicts (at most
        ``check.max_validations``, cached or not, iter_valid_grasps' rule): no
        cached verdict skips a start search (which draws from the rng), so a cold
        and a warm cache examine and yield the same."""
        invalid: set[int] = set()
        starts: dict[int, tuple[HeldObject, tuple]] = {}
        X_WO = self.held_scene.target.X_WO.GetDeterministicValue()

        def searched_starts():
            for _, held, R_WE in candidates:
                if self.searched >= self.check.max_grasps:
                    return
                if held.key in invalid:
                    continue  # examined in this search: no start search again
                found, tried = self.find_start(held, R_WE)
                self.searched += tried
                if found is None:
                    continue
                self.with_start += 1
                starts[held.key] = held, found
                yield held.key, X_WO @ held.X_GO.inverse()

        # Lazy: a verdict is taken before the next candidate is searched.
        for key, _, valid in grasp_verdicts(
            searched_starts(),
            scene=self.held_scene,
            widths=self.widths,
            cache=self.cache,
            max_validations=self.check.max_validations,
            decomposition=self.decomposition,
        ):
            if not valid:
                invalid.add(key)
                continue
            yield starts[key]


def arm_touches_held(scene, q0, held, decomposition=None) -> bool:
    """Whether the Panda at q0, closed to the held object's width, interpenetrates
    anything in ``scene`` (the arm folded onto the held object, say)."""
    robot, model = MakeRobotDiagram(
        scene=scene, static_objects=True, decomposition=decomposition
    )
    context = robot.CreateDefaultContext()
    plant_context = robot.plant().GetMyMutableContextFromRoot(context)
    SetPandaPositions(
        plant=robot.plant(),
        plant_context=plant_context,
        model=model,
        q=q0,
        gripper_width=held.width,
    )
    return bool(find_interpenetrations(robot.plant(), plant_context, tolerance=2e-3))


def place_oracle_start(
    scene: sp.SceneSpec,
    config: RolloutConfig | None = None,
    check: SceneCheckConfig | None = None,
) -> OracleStart:
    """Whether the place oracle, holding the scene's held object, puts it into the
    container without any collision, and if so from which start (with the held
    object in the hand there): the work of place_oracle_completes. The steps, and
    the reasons a verdict gives, are the module docstring's."""
    if scene.task != "place" or scene.container is None:
        raise ValueError(
            f"place_oracle_completes needs a place scene with a container, got "
            f"task {scene.task!r}"
        )
    scene.require_target("the place oracle's held object")
    config = config or RolloutConfig()
    check = check or SceneCheckConfig()
    rng = np.random.default_rng([scene.seed, 0x9AC1E])
    decomposition = config.decomposition
    held, source, widths = held_objects(scene, decomposition)
    if not held:
        return OracleStart(
            OracleVerdict(False, "no grasp of the held object from above")
        )
    try:
        geometry = container_geometry(target_mesh(scene.container, decomposition))
    except sp.SceneSpecError as e:
        return OracleStart(
            OracleVerdict(False, f"the container has no usable cavity ({e})")
        )
    place = Place(scene.container.X_WO.GetDeterministicValue(), geometry)
    points = scene_surface_points(scene, decomposition)
    candidates = release_candidates(points, place, held)
    first = next(candidates, None)
    if first is None:
        return OracleStart(
            OracleVerdict(
                False,
                "no release pose through the open side (no hand orientation leaves "
                "the hand and the held object clear of the scene, "
                f"{len(held)} held grasps)",
            )
        )
    away = held_away(scene)
    robot, model = MakeRobotDiagram(
        scene=away, static_objects=True, decomposition=decomposition
    )
    diff_ik = oracle_diff_ik()
    env = (robot, model, ArmClearance(robot, model, "target"), diff_ik)
    # The held grasp is validated as the open episodes validate it: the object
    # alone on the table (where it waits, upright), same cache.
    held_scene = sp.SceneSpec(
        env_type=0, seed=scene.seed, task="grasp", target=scene.target
    )
    # Verdicts of that scene only (the object's pose), as the open episodes key
    # theirs: the check is a function of the scene, whatever was cached before.
    validity = GraspValidityCache(decomposition.cache_root(), source, scene=held_scene)
    start_failures: collections.Counter[str] = collections.Counter()
    failures: collections.Counter[str] = collections.Counter()
    search = HeldGraspSearch(
        find_start=lambda grip, R_WE: place_start(
            rng, points, place, grip, R_WE, env, check, config, start_failures
        ),
        held_scene=held_scene,
        widths=widths,
        cache=validity,
        check=check,
        decomposition=decomposition,
    )
    for grip, found in search.valid_starts(itertools.chain([first], candidates)):
        q0, X_WE0, waypoints = found
        run_scene = in_hand(scene, X_WE0, grip)
        if arm_touches_held(run_scene, q0, grip, decomposition):
            start_failures["the arm at the start touches the held object"] += 1
            continue
        record = execute_place_episode(
            spec=EpisodeSpec(task="place", index=0, seed=scene.seed),
            scene=run_scene,
            q0=q0,
            policy=WaypointOracle(waypoints, config.oracle),
            object_source=source,
            timings={},
            width=grip.width,
            geometry=geometry,
            held_points=grip.points_O,
            decomposition=decomposition,
        )
        if record.success and not record.collision:
            return OracleStart(
                OracleVerdict(True),
                scene=run_scene,
                q0=q0,
                waypoints=list(waypoints),
                object_source=source,
                held=HeldInHand(
                    width=grip.width,
                    points_O=grip.points_O,
                    geometry=geometry,
                    # The grasp relative to the hand as the arm at q0 holds it
                    # (IK put the TCP within 2 mm of X_WE0).
                    X_EO=diff_ik.tcp_pose(q0).inverse() @ X_WE0 @ grip.X_GO,
                ),
            )
        failures[record.failure_reason] += 1
        if sum(failures.values()) >= check.max_oracle_runs:
            break
    if failures:
        runs = sum(failures.values())
        why = failures.most_common(1)[0][0]
        return OracleStart(
            OracleVerdict(False, f"the oracle run failed ({runs}x): {why}")
        )
    if search.with_start:
        return OracleStart(
            OracleVerdict(
                False,
                f"none of {search.with_start} held grasps with a start survived physics"
                " validation",
            )
        )
    why = start_failures.most_common(1)[0][0] if start_failures else "none tried"
    return OracleStart(
        OracleVerdict(
            False, f"no reachable start behind any release pose (mostly: {why})"
        )
    )


def place_oracle_completes(
    scene: sp.SceneSpec,
    config: RolloutConfig | None = None,
    check: SceneCheckConfig | None = None,
) -> OracleVerdict:
    """The scene generator's oracle hook for place scenes
    (``generate_scene(task="place", oracle=place_oracle_completes)``):
    place_oracle_start's verdict."""
    return place_oracle_start(scene, config, check).verdict


# The generator redraws held objects that fail the check's first step
# (generator.Oracle; held_from_above.py).
place_oracle_completes.held_object_ok = held_object_ok


def generate_place_scene(
    *, env_type: int, seed: int, config=None
) -> tuple[sp.SceneSpec, HeldInHand]:
    """A generated place scene kept only where place_oracle_completes' check
    completes it (``generate_scene(task="place", oracle=...)``), and the held
    object in the hand as that completed run held it (OracleStart.held): what a
    place episode from any start needs. ``config``: the GeneratorConfig.

    Raises:
        GenerationError: no scene of this seed passed the check.
    """
    found: list[HeldInHand] = []

    def place_oracle_completes(scene: sp.SceneSpec) -> OracleVerdict:
        # The generator's hook: the check's verdict; the accepted run's grasp kept.
        start = place_oracle_start(scene)
        if start:
            found.append(start.held)
        return start.verdict

    place_oracle_completes.held_object_ok = held_object_ok
    scene = generate_scene(
        env_type=env_type,
        seed=seed,
        task="place",
        config=config,
        oracle=place_oracle_completes,
    )
    return scene, found[-1]
