"""What every deployed episode shares, whichever method runs it: the learnt models
it loads (cached per worker) and its one simulation diagram (``run_episode_diagram``:
the station, the SkillExecutor running the episode's policy, the ContactMonitor
judging the whole episode on the true geometry, DESIGN §5)."""

import functools
import time
from pathlib import Path

import numpy as np

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.skill_episode import SkillEpisodeRunner
from w2s_drake.skills.skill_execution import ExecutionConfig


@functools.lru_cache(maxsize=2)
def _skill(checkpoint: str, offset: float | None):
    from w2s_drake.skills.bc_policy import BCSkillPolicy

    return BCSkillPolicy(Path(checkpoint), gripper_logit_offset=offset)


@functools.lru_cache(maxsize=2)
def _learnt_policy(checkpoint: str, role: str, action: str):
    """A baseline's policy checkpoint (role "bc2" or "e2e"), checked to be one. A
    BC2 policy's logit is the hand-over, taken as learnt (offset 0); an end-to-end
    policy's is the gripper's, with its checkpoint's offset as a skill's."""
    from w2s_drake.skills.bc_policy import check_policy

    offset = 0.0 if role == "bc2" else None
    return check_policy(
        Path(checkpoint),
        task=None,
        role=role,
        action=action,
        gripper_logit_offset=offset,
    )


@functools.lru_cache(maxsize=2)
def _affordance(checkpoint: str):
    from w2s_drake.affordance.affordance_model import AffordanceModel

    return AffordanceModel(Path(checkpoint))


@functools.lru_cache(maxsize=2)
def _cvae(checkpoint: str):
    from w2s_drake.baselines.cvae_model import CVAEModel

    return CVAEModel(Path(checkpoint))


def run_episode_diagram(
    *,
    scene: sp.SceneSpec,
    policy,
    task: str,
    seed: int,
    q_initial: np.ndarray,
    q0: np.ndarray,
    wall: dict[str, float],
    execution: ExecutionConfig | None = None,
    reach=None,
    observation=None,
    scorer=None,
    video_path: str | None = None,
    meshcat=None,
    held=None,
) -> tuple[EpisodeRecord, SkillEpisodeRunner, dict[str, float]]:
    """Builds the episode's diagram and runs it once: the arm starts at
    ``q_initial``; with ``reach`` (a joint trajectory ending at ``q0``) a
    PipelineSupervisor follows it before the policy runs from ``q0``, else the
    policy runs from ``q0`` (= ``q_initial``) at once. ``scorer``: an
    AffordanceScorer reading ``observation``, scoring the start reached.
    ``held`` (place): the held object (oracles.oracle_start.HeldInHand), in the
    hand from ``q_initial`` on (HeldInHand.runner_arguments).

    Returns (the record, the runner, for its executor's log and the policy's final
    memory, and the run's timings: ``sim_s``, ``start_score``); ``wall["build"]`` and
    ``wall["skill"]`` get the wall seconds of the build and the run.
    """
    t = time.perf_counter()
    place = {} if held is None else held.runner_arguments(scene, q_initial)
    if execution is not None:
        place.pop("execution", None)
    runner = SkillEpisodeRunner(
        **{
            "scene": scene,
            "task": task,
            "execution": execution,
            "q_build": q_initial,
            **place,
        },
        policy=policy,
        video=bool(video_path),
        reach=reach is not None,
        scorer=scorer,
        video_side="robot",
        meshcat=meshcat,
    )
    wall["build"] = time.perf_counter() - t
    t = time.perf_counter()
    timings: dict[str, float] = {}
    record = runner.run(
        spec=EpisodeSpec(task=task, index=0, seed=seed, split="test"),
        q0=np.asarray(q0, float),
        object_source=scene.target.source,
        timings=timings,
        video_path=video_path,
        reach=reach,
        observation=observation,
    )
    wall["skill"] = time.perf_counter() - t
    return record, runner, timings
