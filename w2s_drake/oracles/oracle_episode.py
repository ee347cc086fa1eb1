"""``run_oracle_episode``: one scripted-expert episode of either task from a picklable
EpisodeSpec, the default episode function of ``w2s demos``. Workers call it; it builds
its own Drake diagrams, so nothing unpicklable crosses processes. ``scene_oracle``:
the scene generator's oracle check for either task.
"""

import functools

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.oracles.episode_setup import RolloutConfig
from w2s_drake.oracles.grasp_episode import (
    grasp_oracle_completes,
    run_grasp_oracle_episode,
)
from w2s_drake.oracles.place_bands import run_banded_place_episode
from w2s_drake.oracles.place_episode import run_place_oracle_episode
from w2s_drake.oracles.place_scene_check import place_oracle_completes


def run_oracle_episode(
    spec: EpisodeSpec,
    config: RolloutConfig | None = None,
    *,
    video_path: str | None = None,
    policy=None,
) -> EpisodeRecord:
    """Runs one scripted-expert episode of ``spec.task``. With ``video_path`` (.mp4)
    the episode is also filmed by the scene camera. With a ``policy`` (a SkillPolicy,
    e.g. a learnt skill) that policy runs instead of the oracle in the very same
    episode: scene, start and sensor noise. With ``spec.approach_band`` the grasp
    (approach_bands.py) or the place start (place_bands.py) comes from that band."""
    config = config or RolloutConfig()
    if spec.task == "grasp":
        run = run_grasp_oracle_episode
    elif spec.approach_band:
        run = run_banded_place_episode
    else:
        run = run_place_oracle_episode
    return run(spec, config, video_path=video_path, policy=policy)


def run_unvalidated_oracle_episode(spec: EpisodeSpec) -> EpisodeRecord:
    """run_oracle_episode without the physics validation of the episode's grasp
    (RolloutConfig.validate_grasps off): for ``w2s demos --episode-fn
    w2s_drake.oracles.oracle_episode:run_unvalidated_oracle_episode``, where a
    failed episode costs less than validating every grasp before its episode."""
    return run_oracle_episode(spec, RolloutConfig(validate_grasps=False))


def scene_oracle(task: str, config: RolloutConfig | None = None):
    """The generator's oracle check of a ``task`` scene (``generate_scene(...,
    oracle=scene_oracle(task, config))``): grasp_oracle_completes or
    place_oracle_completes, run with ``config`` (give it the generator's
    decomposition, ``RolloutConfig(decomposition=...)``, so that the check prepares
    the scene's meshes with the same coacd settings and cache)."""
    checks = {"grasp": grasp_oracle_completes, "place": place_oracle_completes}
    if task not in checks:
        raise ValueError(f"task {task!r} is not one of {sorted(checks)}")
    # Named as the check it binds (a generator's rejections and logs name it).
    check = functools.partial(checks[task], config=config or RolloutConfig())
    return functools.update_wrapper(check, checks[task])
