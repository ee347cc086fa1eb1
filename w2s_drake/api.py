"""The public Python API: what a script needs to load or generate scenes, build the
station, ask the oracle for its grasp and start, load a learnt skill, run episodes,
sample starts and check what the wrist camera sees. Every name here is also
``w2s_drake.<name>``, loaded on first use (``import w2s_drake`` stays light).

A session, start to end (docs/api.md walks through it)::

    import numpy as np
    import w2s_drake as w2s

    scene = w2s.generate_scene(env_type=3, seed=0, oracle=True)
    start = w2s.oracle_start(scene)           # the grasp and start it completed from
    oracle = w2s.run_episode(scene, start.oracle(), start.q0)
    skill = w2s.load_policy("models/skills/grasp_cpu", task="grasp")
    learnt = w2s.run_episode(scene, skill, start.q0)   # same scene, start, noise
    print(oracle.success, learnt.success, learnt.failure_reason)
    starts, report = w2s.sample_starts(
        scene, "models/skills/grasp_cpu", 5, rng=np.random.default_rng(0)
    )

The functions are thin: each names the library module doing the work, where the
lower-level pieces (SkillEpisodeRunner for many starts in one scene, StartSampler
for repeated draws) are for scripts that need more.
"""

import collections
import dataclasses as dc
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.fileio import load_yaml_typed
from w2s_drake.oracles.episode_setup import RolloutConfig
from w2s_drake.oracles.grasp_episode import grasp_oracle_start
from w2s_drake.oracles.oracle_episode import scene_oracle
from w2s_drake.oracles.oracle_start import HeldInHand, OracleStart
from w2s_drake.oracles.place_episode import execute_place_episode
from w2s_drake.oracles.place_scene_check import place_oracle_start
from w2s_drake.robot.panda import Q_HOME
from w2s_drake.scenes import generator
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.scenes.generator import (
    GenerationError,
    GeneratorConfig,
    OracleHookError,
    OracleVerdict,
)
from w2s_drake.scenes.scene_file import load_scene, scene_from_yaml
from w2s_drake.scenes.spec import (
    Box,
    Cylinder,
    Mesh,
    SceneObject,
    SceneSpec,
    SceneSpecError,
    Sphere,
    save_scene,
)
from w2s_drake.scenes.user_object import UserObject
from w2s_drake.skills.kinematic_view import KinematicView
from w2s_drake.skills.scene_observation import SceneObservation, observe_scene
from w2s_drake.skills.skill_episode import SkillEpisodeRunner, execute_skill_episode
from w2s_drake.skills.start_sampler import (
    NoStartError,
    SamplingReport,
    StartDomain,
    StartSample,
    StartSampler,
    StartSamplerConfig,
)
from w2s_drake.station.station import MakeStation, Station, StationConfig

if TYPE_CHECKING:  # loaded lazily below
    from w2s_drake.affordance.affordance_model import AffordanceModel
    from w2s_drake.optimisation.start_configuration import (
        SolveStartConfiguration,
        StartOptimiserConfig,
    )
    from w2s_drake.pipeline import (
        PipelineConfig,
        PipelineResult,
        PipelineScenario,
        load_scenario,
        run_pipeline_episode,
        scenario_place_scene,
        scenario_scene,
    )
    from w2s_drake.skills.bc_policy import BCSkillPolicy

# The names whose modules import torch (and torch_geometric, whose import pulls in
# torch._dynamo): loaded on first use (PEP 562), so that the verbs that need none of
# them (``w2s scene``) start without torch.
_LAZY = {
    "AffordanceModel": "w2s_drake.affordance.affordance_model",
    "SolveStartConfiguration": "w2s_drake.optimisation.start_configuration",
    "StartOptimiserConfig": "w2s_drake.optimisation.start_configuration",
    "PipelineConfig": "w2s_drake.pipeline",
    "PipelineResult": "w2s_drake.pipeline",
    "PipelineScenario": "w2s_drake.pipeline",
    "load_scenario": "w2s_drake.pipeline",
    "run_pipeline_episode": "w2s_drake.pipeline",
    "scenario_scene": "w2s_drake.pipeline",
    "scenario_place_scene": "w2s_drake.pipeline",
    "BCSkillPolicy": "w2s_drake.skills.bc_policy",
}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'w2s_drake.api' has no attribute {name!r}")


__all__ = [
    # scenes
    "Box",
    "Cylinder",
    "DecompositionConfig",
    "GenerationError",
    "GeneratorConfig",
    "Mesh",
    "OracleHookError",
    "OracleVerdict",
    "SceneObject",
    "SceneSpec",
    "SceneSpecError",
    "Sphere",
    "UserObject",
    "generate_scene",
    "load_scene",
    "save_scene",
    "scene_from_yaml",
    # the station
    "MakeStation",
    "Station",
    "StationConfig",
    "build_station",
    "Q_HOME",
    # the oracle, policies, episodes
    "BCSkillPolicy",
    "EpisodeRecord",
    "HeldInHand",
    "OracleStart",
    "SkillEpisodeRunner",
    "load_policy",
    "oracle_start",
    "run_episode",
    # starts and what the camera sees
    "KinematicView",
    "NoStartError",
    "SamplingReport",
    "StartDomain",
    "StartSample",
    "StartSampler",
    "StartSamplerConfig",
    "Visibility",
    "sample_starts",
    "target_visibility",
    # choosing a start with the affordance model
    "AffordanceModel",
    "SceneObservation",
    "SolveStartConfiguration",
    "StartOptimiserConfig",
    "observe_scene",
    # the deployed pipeline
    "PipelineConfig",
    "PipelineResult",
    "PipelineScenario",
    "load_scenario",
    "run_pipeline_episode",
    "scenario_place_scene",
    "scenario_scene",
]


def generate_scene(
    *,
    env_type: int,
    seed: int,
    task: str = "grasp",
    config: GeneratorConfig | None = None,
    oracle: "bool | Callable[[SceneSpec], object]" = False,
    target: UserObject | None = None,
    container: UserObject | None = None,
    obstacles: Sequence[UserObject] = (),
    rejections: "collections.Counter[str] | None" = None,
    on_rejection: Callable[[int, str], None] | None = None,
) -> SceneSpec:
    """A valid scene of ``env_type`` (1-6, DESIGN §4): scenes.generator.generate_scene
    with the task's own oracle check and the user's own objects.

    Args:
        env_type, seed, task, config: as generate_scene; the same arguments give
            the same scene.
        oracle: True keeps a scene only if the task's scripted oracle completes it
            (oracle_start); or a hook ``oracle(scene) -> bool | OracleVerdict``.
        target, container, obstacles: the user's own objects (UserObject: a mesh
            file, its units, scale and resting pose), repaired, rested and placed
            instead of library objects (obstacles: placed as well as the library's).
        rejections, on_rejection: every rejected attempt's reason, counted and/or
            reported as it happens (``on_rejection(attempt, reason)``).

    Raises:
        GenerationError: no valid scene within config.max_attempts (every reason
            named, with its count); OracleHookError: the hook raised; MeshError: a
            user object's file is unusable.

    Example::

        reasons = collections.Counter()
        mug = UserObject(path="my_mug.obj", units="mm")
        scene = generate_scene(
            env_type=5, seed=3, target=mug, oracle=True, rejections=reasons
        )
        print(reasons.most_common())
    """
    config = config or GeneratorConfig()
    user = {"target": target, "container": container}
    meshes = {}
    for role, obj in user.items():
        if obj is not None:
            meshes[f"{role}_mesh"] = _prepared_path(obj, seed, config, role)
    if obstacles:
        meshes["obstacle_meshes"] = list(config.obstacle_meshes) + [
            _prepared_path(obj, seed, config, f"obstacles[{i}]")
            for i, obj in enumerate(obstacles)
        ]
    if meshes:
        config = dc.replace(config, **meshes)
    hook = (
        scene_oracle(task, RolloutConfig(decomposition=config.decomposition))
        if oracle is True
        else (oracle or None)
    )
    return generator.generate_scene(
        env_type=env_type,
        seed=seed,
        task=task,
        config=config,
        oracle=hook,
        rejections=rejections,
        on_rejection=on_rejection,
    )


def _prepared_path(obj: UserObject, seed: int, config: GeneratorConfig, field: str):
    """The user object's repaired, rested mesh file (scenes.user_object)."""
    return obj.prepare(seed=seed, config=config.decomposition, field=field).path


def build_station(
    scene: SceneSpec, config: "StationConfig | str | Path | None" = None
) -> Station:
    """The station around ``scene`` (station.MakeStation: plant, PD-controlled arm,
    gripper, wrist RGB-D camera, perception), its config a StationConfig or a
    scenario YAML file of one (e.g. diagrams/station.yaml).

    Example::

        station = build_station(load_scene("scene.yaml"), "diagrams/station.yaml")
        context = station.diagram.CreateDefaultContext()
        station.set_default_state(context)
    """
    if isinstance(config, (str, Path)):
        config = load_yaml_typed(StationConfig, path=Path(config))
    return MakeStation(scene=scene, config=config)


def oracle_start(scene: SceneSpec) -> OracleStart:
    """The scene generator's oracle check of ``scene`` with what it chose: the grasp
    (grasp task), the start q0 it completed the task from, its waypoints and, for
    place, the held object in the hand (oracles.grasp_episode.grasp_oracle_start,
    oracles.place_scene_check.place_oracle_start). Deterministic in the scene (its
    seed seeds the search), and the same search ``generate_scene(oracle=True)``
    ran. Falsy, with ``verdict.reason`` saying why, when the oracle fails.

    Example::

        start = oracle_start(scene)
        if start:
            record = run_episode(start.scene, start.oracle(), start.q0,
                                 held=start.held)
        else:
            print(start.verdict.reason)
    """
    checks = {"grasp": grasp_oracle_start, "place": place_oracle_start}
    if scene.task not in checks:
        raise SceneSpecError(f"task: {scene.task!r} is not one of {sorted(checks)}")
    return checks[scene.task](scene)


def load_policy(
    checkpoint: "str | Path",
    *,
    task: str | None = None,
    weights: str = "best",
    gripper_logit_offset: float | None = None,
) -> "BCSkillPolicy":
    """A learnt skill from its checkpoint directory (``w2s train-skill --out``, or a
    shipped one under models/skills/), checked before use (skills.bc_policy
    .check_policy: files, weights, one finite step, and the task if given).

    Raises:
        CheckpointError: one line naming the file or setting that is wrong.

    Example::

        skill = load_policy("models/skills/grasp_cpu", task="grasp")
        record = run_episode(scene, skill, q0)
    """
    from w2s_drake.skills.bc_policy import check_policy

    return check_policy(
        Path(checkpoint),
        task=task,
        weights=weights,
        gripper_logit_offset=gripper_logit_offset,
    )


def run_episode(
    scene: SceneSpec,
    policy,
    q0: "np.ndarray | Sequence[float]",
    *,
    seed: int | None = None,
    video_path: "str | Path | None" = None,
    held: HeldInHand | None = None,
    object_source: str = "",
) -> EpisodeRecord:
    """Runs ``policy`` through the skill execution in the station from the arm at
    ``q0`` (7 joint angles, rad) and judges it as DESIGN §5 says
    (skills.skill_episode). The scene may hold library or user objects.

    Args:
        scene: the scene (its target is grasped, or held when placing).
        policy: a SkillPolicy: ``oracle_start(scene).oracle()``, load_policy(...),
            a baseline, or any object with ``initial_memory()`` and
            ``act(observation, memory)``.
        q0: the start.
        seed: the sensor noise's seed (default: the scene's seed); the same seed
            gives two policies the same noise.
        video_path: film the episode with the scene camera to this MP4.
        held: place only: the held object and its grasp (OracleStart.held). The
            object is put in the hand at q0 before the simulation starts, at
            X_WE(q0) @ held.X_EO, the fingers closed to ``held.width``
            (HeldInHand.scene_at), so any start serves: the oracle's, a sampled
            one, a chosen one; the scene may be OracleStart.scene or the scene
            as generated (the object waiting on the table).
        object_source: the target's provenance for the record (default: the
            scene's target.source).

    Returns:
        The EpisodeRecord: ``success``, ``collision``, ``failure_reason``, the
        per-step clouds, poses and actions, ``timings``.

    Example::

        record = run_episode(scene, load_policy("models/skills/grasp_cpu"), q0,
                             video_path="out/episode.mp4")
        print(record.success, record.failure_reason, record.num_steps)
        # Place from a sampled start, the object in the hand as the oracle held it.
        start = oracle_start(place_scene)
        q = sample_starts(place_scene, domain, 1, rng=rng)[0][0].q
        record = run_episode(place_scene, start.oracle(q0=q), q, held=start.held)
    """
    q0 = np.asarray(q0, dtype=float)
    if q0.shape != (7,) or not np.all(np.isfinite(q0)):
        raise ValueError(f"q0: need 7 finite joint angles, got {q0.tolist()}")
    task = scene.task
    if task == "place" and held is None:
        raise ValueError(
            "a place episode needs the held object and its grasp: pass "
            "held=OracleStart.held"
        )
    spec = EpisodeSpec(task=task, index=0, seed=scene.seed if seed is None else seed)
    source = object_source or scene.require_target("an episode").source
    video = str(video_path) if video_path else None
    if task == "place":
        return execute_place_episode(
            spec=spec,
            scene=held.scene_at(scene, q0),
            q0=q0,
            policy=policy,
            object_source=source,
            timings={},
            width=held.width,
            geometry=held.geometry,
            held_points=held.points_O,
            video_path=video,
        )
    return execute_skill_episode(
        spec=spec,
        scene=scene,
        q0=q0,
        policy=policy,
        object_source=source,
        timings={},
        video_path=video,
    )


def sample_starts(
    scene: SceneSpec,
    domain: "StartDomain | str | Path",
    n: int,
    *,
    rng: np.random.Generator,
    config: StartSamplerConfig | None = None,
    looking_away: bool = False,
) -> tuple[list[StartSample], SamplingReport]:
    """Up to ``n`` start configurations for a skill in ``scene``: collision-free at
    the planner's margin, inside the joint limits, the wrist camera on the target
    with at least ``config.min_target_pixels`` of it visible in the label image
    (occlusion counted), drawn across the skill's start domain and beyond it
    (skills.start_sampler). ``domain`` is a StartDomain or a skill checkpoint
    directory holding its start_domain.json. The report says why candidates were
    rejected. For many draws in one scene, build one StartSampler.

    Raises:
        NoStartError: not one start was found.

    Example::

        starts, report = sample_starts(scene, "models/skills/grasp_cpu", 3,
                                       rng=np.random.default_rng(0))
        print(report.summary(), [s.target_pixels for s in starts])
    """
    if not isinstance(domain, StartDomain):
        domain = StartDomain.load(Path(domain))
    sampler = StartSampler(scene=scene, domain=domain, config=config)
    return sampler.sample(rng, n, looking_away=looking_away)


@dc.dataclass(frozen=True)
class Visibility:
    """What the wrist camera sees of the skill's target with the arm at q."""

    # Target pixels in the wrist label image (other objects and the arm occlude).
    pixels: int
    # Camera-to-target-centre distance, m, and the centre's angle off the optical
    # axis, rad.
    distance_m: float
    view_angle_rad: float

    def __bool__(self) -> bool:
        return self.pixels > 0


def target_visibility(
    scene_or_view: "SceneSpec | KinematicView", q: "np.ndarray | Sequence[float]"
) -> Visibility:
    """How much of the skill's target (the grasp target, or the container) the wrist
    camera sees with the arm at ``q``: the label image rendered from the
    configuration (KinematicView.target_pixels), so objects in between occlude it;
    unlike skills.start_pose.camera_sees, which tests only whether a point lies in
    the field of view of a TCP pose. Truthy iff any target pixel shows. Pass a
    KinematicView (StartSampler.view) to check many q without rebuilding.

    Example::

        view = KinematicView(scene=scene, margin_m=0.02)
        seen = target_visibility(view, q)
        print(seen.pixels, seen.distance_m)
    """
    view = scene_or_view
    if isinstance(view, SceneSpec):
        view = KinematicView(scene=view, margin_m=StartSamplerConfig().margin_m)
    q = np.asarray(q, dtype=float)
    distance, angle = view.view_of_target(q)
    return Visibility(view.target_pixels(q), distance, angle)
