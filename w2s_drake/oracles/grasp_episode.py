"""The grasp oracle's episode: a library target alone on the table, a physically
validated grasp chosen first, a start behind its pre-grasp, the scripted expert run
through the skill execution; and ``grasp_oracle_completes``, the scene generator's
oracle check for a grasp scene of any env type (its grasps and starts come through
the structure's open side: scene_grasps.py).
"""

import collections
import time

import numpy as np
from pydrake.math import RigidTransform

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.oracles.approach_bands import banded_grasp_setup
from w2s_drake.oracles.episode_setup import (
    UNUSABLE_OBJECT,
    EpisodeSetupError,
    RolloutConfig,
    home_tcp_rotation,
    open_grasp_scene,
    oracle_diff_ik,
    oracle_reaches,
    start_ik,
    target_mesh,
    world_grasps,
)
from w2s_drake.oracles.grasp_annotations import explain_no_grasp, load_or_sample_grasps
from w2s_drake.oracles.grasp_validation import (
    PREGRASP,
    GraspValidityCache,
    iter_valid_grasps,
    scene_digest,
    validate_grasp_in_station,
)
from w2s_drake.oracles.oracle_start import OracleStart
from w2s_drake.oracles.scene_grasps import (
    MIN_RISE,
    ArmClearance,
    SceneCheckConfig,
    headroom,
    order_scene_grasps,
    scene_grasp_candidates,
    scene_start,
    scene_surface_points,
    support_scene,
    target_surface_points,
)
from w2s_drake.oracles.waypoint_oracle import (
    WaypointOracle,
    grasp_waypoints,
    order_grasps,
)
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.generator import OracleVerdict
from w2s_drake.scenes.mesh import mesh_hash
from w2s_drake.skills.skill_episode import execute_skill_episode
from w2s_drake.skills.start_pose import (
    approach_start_pose,
    camera_sees,
)
from w2s_drake.station.station import (
    MakeRobotDiagram,
)


def _grasp_setup(rng, spec, config, decomposition):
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
        mesh = instance.mesh()
        cache = decomposition.cache_root()
        grasps = load_or_sample_grasps(
            mesh=mesh, source=instance.source, cache_root=cache
        )
        X_WO = scene.target.X_WO.GetDeterministicValue()
        candidates = world_grasps(grasps, X_WO)
        if not candidates:
            if spec.target_object is not None:
                # The same object again would not do better: say why it has none.
                why = explain_no_grasp(mesh) or "none on this pose"
                raise EpisodeSetupError(
                    f"{instance.source}: no grasp from above: {why}"
                )
            reasons.append(f"{instance.source}: no grasp from above")
            continue
        # Verdicts of this scene only: the episode is a function of its spec.
        validity = GraspValidityCache(cache, instance.source, scene=scene)
        found = _grasp_and_start(rng, scene, candidates, grasps, mesh, validity, config)
        if found is not None:
            scene.seed = spec.seed
            return scene, instance, *found
        reasons.append(
            f"{instance.source}: no grasp that survived physics validation has a"
            " reachable start"
        )
    raise EpisodeSetupError("; ".join(reasons))


def _grasp_and_start(rng, scene, candidates, grasps, mesh, validity, config):
    """(X_WG, q0): the first physically valid grasp among ``candidates`` in the
    oracle's preference order that has a reachable approach start, and that start;
    None if none has."""
    robot, model = MakeRobotDiagram(
        scene=scene, static_objects=True, decomposition=config.decomposition
    )
    p_WCom = scene.target.X_WO.GetDeterministicValue() @ mesh.center_mass
    # The grasp is chosen before the start, as from a nominal start: the hand in its
    # home orientation 30 cm above the centre of mass.
    X_WNominal = RigidTransform(
        home_tcp_rotation(robot, model), p_WCom + [0.0, 0.0, 0.3]
    )
    candidates = order_grasps(candidates, p_WCom=p_WCom, X_WE0=X_WNominal)
    diff_ik = oracle_diff_ik()
    for _, X_WG in iter_valid_grasps(
        candidates,
        scene=scene,
        widths=[g.width for g in grasps],
        cache=validity,
        max_validations=config.max_grasp_validations,
        decomposition=config.decomposition,
        validate=config.validate_grasps,
    ):
        q0 = _approach_start(rng, robot, model, X_WG, p_WCom, diff_ik, config)
        if q0 is not None:
            return X_WG, q0
    return None


def _oracle_reaches(diff_ik, X_WG, q0, config) -> bool:
    """oracle_reaches for the grasp oracle at X_WG. Arriving pressed against a limit
    leaves no room to correct for tracking error, hence the 0.1 rad margin."""
    policy = WaypointOracle(grasp_waypoints(X_WG, PREGRASP), config.oracle)
    return oracle_reaches(diff_ik, policy, q0, limit_margin=0.1)


def _approach_start(rng, robot, model, X_WG, p_WT, diff_ik, config):
    """Joint angles of a start from approach_start_pose for grasp X_WG: at least
    12 cm above the table, the target's centre p_WT in view, IK-reachable clear of
    the scene, and the oracle's path from it reaches the grasp; None if no try of
    config.max_start_tries gives one."""
    for _ in range(config.max_start_tries):
        X_WE = approach_start_pose(rng, X_WG, PREGRASP)
        if X_WE.translation()[2] < 0.12 or not camera_sees(X_WE, p_WT):
            continue
        q = start_ik(robot, model, X_WE, min_distance=0.01)
        if q is not None and _oracle_reaches(diff_ik, X_WG, q, config):
            return q
    return None


def grasp_oracle_start(
    scene: sp.SceneSpec,
    config: RolloutConfig | None = None,
    check: SceneCheckConfig | None = None,
) -> OracleStart:
    """Whether the grasp oracle grasps and lifts the scene's target without any
    collision, and if so from which grasp and start: the work of
    grasp_oracle_completes (the scene generator's oracle hook,
    ``generate_scene(oracle=grasp_oracle_completes)``). The oracle ignores
    obstacles, so a scene it completes is one a converged skill can.

    Every annotated grasp whose approach comes through the structure's open side
    (from above down to horizontal, from any side: scene_grasps) is a candidate, in
    order of cost; for each in turn, up to the budgets of ``check``, a start is
    looked for behind its pre-grasp (start_pose.approach_start_pose, on a hand path
    clear of the scene), the grasp is validated in physics (reach, close, lift,
    shake, on the target and its support alone), and the oracle is run from the
    start in the whole scene. The result's verdict is truthy iff a run succeeded
    (then it carries that run's grasp, start and waypoints); otherwise
    its reason names the step that failed: no grasp at all, no grasp through the
    open side, no reachable start, none survived physics validation, or the oracle
    run failed (and why).
    """
    if scene.task != "grasp":
        raise ValueError(
            f"grasp_oracle_completes needs a grasp scene, got {scene.task!r}"
        )
    config = config or RolloutConfig()
    check = check or SceneCheckConfig()
    rng = np.random.default_rng([scene.seed, 0x0AC1E])
    decomposition = config.decomposition
    cache = decomposition.cache_root()
    mesh = target_mesh(scene.target, decomposition)
    # Library provenance names the annotations; any other mesh its content ("user"
    # is every user's mesh).
    source = scene.target.source
    if source.count("/") != 2:
        source = f"mesh_{mesh_hash(mesh)[:16]}"
    grasps = load_or_sample_grasps(mesh=mesh, source=source, cache_root=cache)
    if not grasps:
        return OracleStart(
            OracleVerdict(False, "no grasp at all (no antipodal grasp fits)")
        )
    X_WO = scene.target.X_WO.GetDeterministicValue()
    points_W = scene_surface_points(scene, decomposition)
    target_points_O = target_surface_points(mesh)
    room = headroom((X_WO @ target_points_O.T).T, points_W)
    if room < MIN_RISE:
        return OracleStart(
            OracleVerdict(
                False, f"no room to lift the target ({room * 100:.1f} cm above it)"
            )
        )
    candidates = scene_grasp_candidates(
        grasps, X_WO, points_W, target_points_O, pregrasp=PREGRASP
    )
    if not candidates:
        return OracleStart(
            OracleVerdict(
                False,
                f"no grasp through the open side (none of {len(grasps)} leaves the open"
                " hand clear of the scene)",
            )
        )
    robot, model = MakeRobotDiagram(
        scene=scene, static_objects=True, decomposition=decomposition
    )
    p_WCom = X_WO @ mesh.center_mass
    X_WNominal = RigidTransform(
        home_tcp_rotation(robot, model), p_WCom + [0.0, 0.0, 0.3]
    )
    ordered = order_scene_grasps(candidates, p_WCom=p_WCom, X_WNominal=X_WNominal)
    # Validated on the target and its support alone, cached under their own key.
    support = support_scene(scene, decomposition)
    validity = GraspValidityCache(cache, f"{source}@support_{scene_digest(support)}")
    diff_ik = oracle_diff_ik()
    clearance = ArmClearance(robot, model, scene.target.name)
    with_start = validations = 0
    start_failures: collections.Counter[str] = collections.Counter()
    failures: collections.Counter[str] = collections.Counter()
    searched = 0
    for grasp in ordered:
        if searched >= check.max_grasps:
            break
        X_WG = grasp.X_WG
        q0, tried = scene_start(
            rng,
            robot,
            model,
            grasp,
            points_W,
            p_WCom,
            clearance=clearance,
            diff_ik=diff_ik,
            config=config.oracle,
            check=check,
            failures=start_failures,
        )
        searched += tried
        if q0 is None:
            continue
        with_start += 1
        # The budget counts every examined grasp, its verdict cached or not, so
        # that the check does not depend on what earlier checks cached.
        if validations >= check.max_validations:
            break
        validations += 1
        known = validity.get(grasp.key)
        if known is None:
            known = validate_grasp_in_station(
                support,
                X_WG,
                width=grasp.width,
                closed_loop=False,
                decomposition=decomposition,
            )
            validity.put(grasp.key, *known)
        if not known[0]:
            continue
        record = execute_skill_episode(
            spec=EpisodeSpec(task="grasp", index=0, seed=scene.seed),
            scene=scene,
            q0=q0,
            policy=WaypointOracle(grasp_waypoints(X_WG, PREGRASP), config.oracle),
            object_source=source,
            timings={},
            decomposition=decomposition,
        )
        if record.success and not record.collision:
            return OracleStart(
                OracleVerdict(True),
                scene=scene,
                q0=q0,
                X_WG=X_WG,
                width=grasp.width,
                waypoints=grasp_waypoints(X_WG, PREGRASP),
                object_source=source,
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
    if with_start:
        return OracleStart(
            OracleVerdict(
                False,
                f"none of {with_start} open-side grasps with a start survived physics"
                " validation",
            )
        )
    why = start_failures.most_common(1)[0][0] if start_failures else "none tried"
    return OracleStart(
        OracleVerdict(
            False,
            f"no reachable start behind any open-side grasp (mostly: {why})",
        )
    )


def grasp_oracle_completes(
    scene: sp.SceneSpec,
    config: RolloutConfig | None = None,
    check: SceneCheckConfig | None = None,
) -> OracleVerdict:
    """The scene generator's oracle hook for grasp scenes
    (``generate_scene(oracle=grasp_oracle_completes)``): grasp_oracle_start's
    verdict."""
    return grasp_oracle_start(scene, config, check).verdict


def run_grasp_oracle_episode(
    spec: EpisodeSpec,
    config: RolloutConfig,
    *,
    video_path: str | None = None,
    policy=None,
) -> EpisodeRecord:
    """One grasp episode (see run_oracle_episode): an open scene, a validated grasp,
    a start behind its pre-grasp, the oracle (or ``policy``) from there. With
    ``spec.approach_band`` the grasp comes from that band (approach_bands.py)."""
    timings: dict[str, float] = {}
    start = time.perf_counter()
    rng = np.random.default_rng([spec.seed, 0xD3])
    decomposition = config.decomposition
    if spec.approach_band:
        setup = banded_grasp_setup(rng, spec, config, decomposition)
    else:
        setup = _grasp_setup(rng, spec, config, decomposition)
    timings["setup_s"] = time.perf_counter() - start
    scene, instance, X_WG, q0 = setup
    record = execute_skill_episode(
        spec=spec,
        scene=scene,
        q0=q0,
        policy=policy or WaypointOracle(grasp_waypoints(X_WG, PREGRASP), config.oracle),
        object_source=instance.source,
        timings=timings,
        video_path=video_path,
        decomposition=decomposition,
    )
    return record
