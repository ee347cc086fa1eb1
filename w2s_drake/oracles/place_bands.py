"""Place demonstrations in approach bands: the place episode of an EpisodeSpec with
an ``approach_band``, so that the cloned place skill also learns to carry an object
in at a tilt or nearly horizontally, as shelves and cubbies need.

The place oracle keeps the hand's orientation from its start to the release, so the
band is that of the hand's approach (its +z from straight down: top under 30
degrees, oblique 30-60, horizontal 60-100) all the way. A banded episode:

1. takes a held object at one of its validated grasps from above and a container on
   the open table, as the open place episodes do (place_episode.held_grasp,
   table_object), and with the band's RAISED_FRACTION chance lifts the container
   onto a board (approach_bands.raise_on_board), so that a horizontal hand carries
   the object in above the rim with the arm clear of the table;
2. draws release orientations in the band (the wrist camera looking at the
   container from PLACE_BAND_ELEVATION, a random azimuth about the robot's side and
   a roll, as the open starts turn), keeps those whose route clears the scene
   (place_scene_check.release_clear: above the container, down, the retreat, swept
   back by the least start distance), and for each looks for a start behind the
   pose above the container as the place scene check does
   (place_scene_check.place_start: start_pose.approach_start_pose, tilted up to 25
   degrees, 4-20 cm back, twisted up to 20; the hand kept in the band; the camera on
   the container; IK; the kinematic dry run with the arm clear);
3. runs the oracle (or the policy) from there with the object in the hand.

The open place episodes (no band) are unchanged: their starts look at the container
from 35-80 degrees of elevation (0-45 degrees from straight down).
"""

import collections
import time

import numpy as np

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.oracles.approach_bands import (
    RAISED_FRACTION,
    in_band,
    raise_on_board,
)
from w2s_drake.oracles.episode_setup import (
    UNUSABLE_OBJECT,
    EpisodeSetupError,
    RolloutConfig,
    oracle_diff_ik,
    table_object,
)
from w2s_drake.oracles.place_episode import (
    CONTAINER_BEARING,
    CONTAINER_RADIUS,
    CONTAINER_RGBA,
    HELD_RGBA,
    clear_width,
    container_geometry,
    execute_place_episode,
    held_grasp,
)
from w2s_drake.oracles.place_scene_check import (
    HeldObject,
    Place,
    arm_touches_held,
    held_away,
    in_hand,
    place_start,
    release_clear,
    release_rotation,
)
from w2s_drake.oracles.scene_grasps import (
    ArmClearance,
    SceneCheckConfig,
    object_surface_points,
    scene_surface_points,
)
from w2s_drake.oracles.waypoint_oracle import WaypointOracle
from w2s_drake.scenes import spec as sp
from w2s_drake.station.station import MakeRobotDiagram

# The wrist camera's elevation above the container per band, degrees: the camera
# looks 10 degrees towards the TCP, so the hand's +z is 80 degrees less the
# elevation from straight down (within about 2, with the roll).
PLACE_BAND_ELEVATION = {
    "top": (52.0, 80.0),
    "oblique": (22.0, 48.0),
    "horizontal": (2.0, 18.0),
}
# Release orientations drawn per container, at most.
RELEASE_DRAWS = 24


def band_release_rotation(rng: np.random.Generator, p_WK: np.ndarray, band: str):
    """A random hand orientation R_WE for carrying into the container at p_WK in
    ``band`` (PLACE_BAND_ELEVATION; azimuth and roll as start_pose draws them)."""
    elevation = rng.uniform(*PLACE_BAND_ELEVATION[band])
    return release_rotation(
        p_WK, elevation, rng.uniform(-0.9, 0.9), rng.uniform(-0.5, 0.5)
    )


def _banded_place_setup(rng, spec, config, decomposition, check):
    band = spec.approach_band
    reasons = []
    for _ in range(config.max_object_tries):
        held = held_grasp(
            rng, spec.split, decomposition, config, user=spec.target_object
        )
        if held is None:
            raise EpisodeSetupError("no held object with a validated grasp")
        instance, held_obj, X_OG, width = held
        try:
            container, box = table_object(
                rng,
                kind="container",
                name="container",
                rgba=CONTAINER_RGBA,
                split=spec.split,
                radius=CONTAINER_RADIUS,
                bearing=CONTAINER_BEARING,
                decomposition=decomposition,
                user=spec.container_object,
            )
        except UNUSABLE_OBJECT as e:
            reasons.append(str(e))
            continue
        held_obj.rgba = HELD_RGBA
        scene = sp.SceneSpec(
            env_type=0,
            seed=spec.seed,
            task="place",
            target=held_obj,
            container=container,
        )
        if rng.random() < RAISED_FRACTION[band]:
            raise_on_board(rng, scene, decomposition, obj=container)
        found = _carry_in(
            rng, scene, box, X_OG, width, band, config, check, decomposition
        )
        if isinstance(found, str):
            reasons.append(f"{box.source} holding {instance.source}: {found}")
            continue
        return (instance, box, *found)
    raise EpisodeSetupError("; ".join(reasons))


def _carry_in(rng, scene, box, X_OG, width, band, config, check, decomposition):
    """(scene with the object in the hand, q0, waypoints, HeldObject, geometry) of
    a start in ``band``; or why there is none (a string)."""
    geometry = container_geometry(box.mesh())
    X_WK = scene.container.X_WO.GetDeterministicValue()
    place = Place(X_WK, geometry)
    at_origin = sp.SceneObject(shape=scene.target.shape)
    points_O = object_surface_points(at_origin, decomposition)
    X_GO = X_OG.inverse()
    held = HeldObject(-1, X_GO, clear_width(points_O, X_GO, width), points_O)
    points = scene_surface_points(scene, decomposition)
    robot, model = MakeRobotDiagram(
        scene=held_away(scene), static_objects=True, decomposition=decomposition
    )
    env = (robot, model, ArmClearance(robot, model, "target"), oracle_diff_ik())
    failures: collections.Counter[str] = collections.Counter()
    searched = 0
    for _ in range(RELEASE_DRAWS):
        if searched >= check.max_grasps:
            break
        R_WE = band_release_rotation(rng, X_WK.translation(), band)
        if not release_clear(points, place.waypoints(R_WE, held), held):
            failures["no clear route into the container"] += 1
            continue
        found, tried = place_start(
            rng,
            points,
            place,
            held,
            R_WE,
            env,
            check,
            config,
            failures,
            keep=lambda X: in_band(X, band),
        )
        searched += tried
        if found is None:
            continue
        q0, X_WE0, waypoints = found
        run_scene = in_hand(scene, X_WE0, held)
        if arm_touches_held(run_scene, q0, held, decomposition):
            failures["the arm at the start touches the held object"] += 1
            continue
        return run_scene, q0, waypoints, held, geometry
    why = failures.most_common(1)[0][0] if failures else "none tried"
    return f"no {band} start (mostly: {why})"


def run_banded_place_episode(
    spec: EpisodeSpec,
    config: RolloutConfig,
    *,
    video_path: str | None = None,
    policy=None,
    check: SceneCheckConfig | None = None,
) -> EpisodeRecord:
    """The place episode of ``spec.approach_band`` (see the module docstring);
    ``policy`` replaces the oracle in the same episode."""
    timings: dict[str, float] = {}
    start = time.perf_counter()
    rng = np.random.default_rng([spec.seed, 0x9A, 0xBA])
    decomposition = config.decomposition
    check = check or SceneCheckConfig()
    setup = _banded_place_setup(rng, spec, config, decomposition, check)
    instance, box, scene, q0, waypoints, held, geometry = setup
    timings["setup_s"] = time.perf_counter() - start
    return execute_place_episode(
        spec=spec,
        scene=scene,
        q0=q0,
        policy=policy or WaypointOracle(waypoints, config.oracle),
        object_source=f"{instance.source}->{box.source}",
        timings=timings,
        width=held.width,
        geometry=geometry,
        held_points=held.points_O,
        video_path=video_path,
        decomposition=decomposition,
    )
