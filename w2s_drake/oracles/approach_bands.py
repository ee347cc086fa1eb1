"""Grasp demonstrations in approach bands: the grasp episode of an EpisodeSpec with an
``approach_band`` (datasets.episode.APPROACH_BANDS: top, within 30 degrees of
straight down; oblique, 30-60; horizontal, 60-100), so that the cloned skill learns
the approaches that shelves and cubbies need, not only those from above.

The open episodes (no band) choose among grasps from above ranked from a nominal pose
above the object, which almost never picks a horizontal one. A banded episode:

1. puts a library object (or the user's, ``EpisodeSpec.target_object``) down on
   the open table as they do, and with the band's
   RAISED_FRACTION chance lifts it onto a board BOARD_HEIGHT high whose top is the
   object's footprint plus BOARD_MARGIN (a pedestal: a horizontal hand passes beside
   its edge, below the object, where on the table its palm would hit the table);
2. takes the scene check's grasp candidates (scene_grasps.scene_grasp_candidates:
   every annotation, also turned by 15 degrees about its contact line, both finger
   orderings, the open hand clear of the table and the board on the way in and up)
   whose approach lies in the band, ordered as the scene check orders them;
3. for each in turn looks for a start behind its pre-grasp
   (start_pose.approach_start_pose, as every grasp start; scene_grasps.scene_start:
   the camera on the target, the hand path clear, IK, the arm clear along the
   oracle's kinematic dry run), and validates the grasp in physics (reach, close,
   lift, shake, the closed-loop oracle: grasp_validation) once a start is found,
   cached per object, scene and grasp key (GraspValidityCache ``<source>@bands``
   with the scene: a verdict holds for the pose it was validated at only). At most
   ``RolloutConfig.max_grasp_validations`` grasps with a start are examined, cached
   or not, so the episode is a function of its spec alone.

A library object with no grasp in the band is drawn again; the episode's setup error
then says ``no grasp in the <band> band`` with the range of the object's clear
grasps. A user's object with none fails at once with that reason (drawing it again
would not give it one).
"""

import collections

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from w2s_drake.datasets.episode import APPROACH_BANDS, EpisodeSpec
from w2s_drake.oracles.episode_setup import (
    UNUSABLE_OBJECT,
    EpisodeSetupError,
    RolloutConfig,
    home_tcp_rotation,
    open_grasp_scene,
    oracle_diff_ik,
)
from w2s_drake.oracles.grasp_annotations import load_or_sample_grasps
from w2s_drake.oracles.grasp_validation import (
    PREGRASP,
    GraspValidityCache,
    validate_grasp_in_station,
)
from w2s_drake.oracles.scene_grasps import (
    ArmClearance,
    SceneCheckConfig,
    SceneGrasp,
    order_scene_grasps,
    scene_grasp_candidates,
    scene_start,
    scene_surface_points,
    target_surface_points,
)
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.scenes.placement import collision_points
from w2s_drake.scenes.structures import STRUCTURE_RGBA
from w2s_drake.station.station import MakeRobotDiagram

# Chance that a banded episode's target stands on a board, per band.
RAISED_FRACTION = {"top": 0.25, "oblique": 0.5, "horizontal": 1.0}
# The board's height (its top above the table), m, and how far its top reaches
# beyond the target's footprint on every side, m.
BOARD_HEIGHT = (0.04, 0.20)
BOARD_MARGIN = 0.01


def approach_angle(X_WG: RigidTransform) -> float:
    """The angle between grasp X_WG's approach (the hand's +z) and straight down,
    degrees: 0 from above, 90 horizontal, above 90 rising."""
    z = X_WG.rotation().matrix()[:, 2]
    return float(np.degrees(np.arccos(np.clip(-z[2], -1.0, 1.0))))


def in_band(X_WG: RigidTransform, band: str) -> bool:
    """Whether grasp X_WG's approach_angle lies in ``band`` ([lo, hi) degrees)."""
    lo, hi = APPROACH_BANDS[band]
    return lo <= approach_angle(X_WG) < hi


def band_grasps(candidates: list[SceneGrasp], band: str) -> list[SceneGrasp]:
    """The candidates whose approach lies in ``band`` (in their order)."""
    if band not in APPROACH_BANDS:
        raise ValueError(f"band {band!r} is not one of {', '.join(APPROACH_BANDS)}")
    return [c for c in candidates if in_band(c.X_WG, band)]


def no_grasp_in_band(source: str, band: str, candidates: list[SceneGrasp]) -> str:
    """The setup's reason when no candidate lies in ``band``."""
    lo, hi = APPROACH_BANDS[band]
    if not candidates:
        return f"{source}: no grasp in the {band} band (no clear grasp at all)"
    angles = [approach_angle(c.X_WG) for c in candidates]
    return (
        f"{source}: no grasp in the {band} band ({lo:.0f}-{hi:.0f} deg from "
        f"straight down; its {len(candidates)} clear grasps approach at "
        f"{min(angles):.0f}-{max(angles):.0f} deg)"
    )


def raise_on_board(
    rng: np.random.Generator,
    scene: sp.SceneSpec,
    decomposition: DecompositionConfig,
    obj: sp.SceneObject | None = None,
) -> sp.SceneObject:
    """Lifts ``obj`` (default: the scene's target) onto a new board (a fixed box
    BOARD_HEIGHT high, its top the object's footprint grown by BOARD_MARGIN), in
    place; returns the board. The object rests on the board as it rested on the
    table."""
    target = obj or scene.require_target("a raised target")
    X_WO = target.X_WO.GetDeterministicValue()
    points_W = (X_WO @ collision_points(target.shape, decomposition).T).T
    lo, hi = points_W[:, :2].min(axis=0), points_W[:, :2].max(axis=0)
    height = float(rng.uniform(*BOARD_HEIGHT))
    size = [*(hi - lo + 2 * BOARD_MARGIN), height]
    board = sp.SceneObject(
        name="board",
        shape=sp.Box(size=[float(s) for s in size]),
        X_WO=Transform(RigidTransform([*((lo + hi) / 2), height / 2])),
        fixed=True,
        rgba=list(STRUCTURE_RGBA),
    )
    target.X_WO = Transform(RigidTransform([0.0, 0.0, height]) @ X_WO)
    scene.structure = [*scene.structure, board]
    return board


def banded_grasp_setup(
    rng: np.random.Generator,
    spec: EpisodeSpec,
    config: RolloutConfig,
    decomposition: DecompositionConfig,
    check: SceneCheckConfig | None = None,
):
    """(scene, instance, X_WG, q0) of a grasp episode in ``spec.approach_band``
    (see the module docstring).

    Raises:
        EpisodeSetupError: no object of ``config.max_object_tries`` had a valid
            grasp in the band with a reachable start; the reasons per object.
    """
    band = spec.approach_band
    check = check or SceneCheckConfig()
    cache = decomposition.cache_root()
    reasons = []
    for _ in range(config.max_object_tries):
        try:
            scene, instance = open_grasp_scene(
                rng,
                split=spec.split,
                decomposition=decomposition,
                user=spec.target_object,
            )
        except UNUSABLE_OBJECT as e:
            reasons.append(str(e))
            continue
        if rng.random() < RAISED_FRACTION[band]:
            raise_on_board(rng, scene, decomposition)
        mesh = instance.mesh()
        grasps = load_or_sample_grasps(
            mesh=mesh, source=instance.source, cache_root=cache
        )
        X_WO = scene.target.X_WO.GetDeterministicValue()
        points = scene_surface_points(scene, decomposition)
        candidates = scene_grasp_candidates(
            grasps, X_WO, points, target_surface_points(mesh), pregrasp=PREGRASP
        )
        inside = band_grasps(candidates, band)
        if not inside:
            if spec.target_object is not None:
                raise EpisodeSetupError(
                    no_grasp_in_band(instance.source, band, candidates)
                )
            reasons.append(no_grasp_in_band(instance.source, band, candidates))
            continue
        # Verdicts of this scene only (the object's pose, the board): the
        # episode is a function of its spec.
        validity = GraspValidityCache(cache, f"{instance.source}@bands", scene=scene)
        found = _band_grasp_and_start(
            rng, scene, inside, mesh, points, validity, config, check
        )
        if found is not None:
            scene.seed = spec.seed
            return scene, instance, *found
        reasons.append(
            f"{instance.source}: no {band} grasp with a reachable start survived "
            "physics validation"
        )
    raise EpisodeSetupError("; ".join(reasons))


def _band_grasp_and_start(rng, scene, inside, mesh, points, validity, config, check):
    """(X_WG, q0) of the first grasp of ``inside`` (in the scene check's order)
    with a start behind it that is valid in physics; None if none."""
    robot, model = MakeRobotDiagram(
        scene=scene, static_objects=True, decomposition=config.decomposition
    )
    p_WCom = scene.target.X_WO.GetDeterministicValue() @ mesh.center_mass
    X_WNominal = RigidTransform(
        home_tcp_rotation(robot, model), p_WCom + [0.0, 0.0, 0.3]
    )
    ordered = order_scene_grasps(inside, p_WCom=p_WCom, X_WNominal=X_WNominal)
    clearance = ArmClearance(robot, model, scene.target.name)
    diff_ik = oracle_diff_ik()
    failures: collections.Counter[str] = collections.Counter()
    searched = examined = 0
    for grasp in ordered:
        if searched >= check.max_grasps:
            break
        # Every grasp is searched for a start, its verdict cached or not: skipping
        # one known invalid would change the rng's draws for the next ones.
        q0, tried = scene_start(
            rng,
            robot,
            model,
            grasp,
            points,
            p_WCom,
            clearance=clearance,
            diff_ik=diff_ik,
            config=config.oracle,
            check=check,
            failures=failures,
        )
        searched += tried
        if q0 is None:
            continue
        if not config.validate_grasps:
            return grasp.X_WG, q0
        # The budget counts every examined grasp, cached or not (as
        # iter_valid_grasps): a warm cache only saves time.
        if examined >= config.max_grasp_validations:
            return None
        examined += 1
        known = validity.get(grasp.key)
        if known is None:
            known = validate_grasp_in_station(
                scene, grasp.X_WG, width=grasp.width, decomposition=config.decomposition
            )
            validity.put(grasp.key, *known)
        if known[0]:
            return grasp.X_WG, q0
    return None
