"""``run_oracle_episode``: one scripted-expert episode of either task from a picklable
EpisodeSpec, the default episode function of ``w2s demos``. Workers call it; it builds
its own Drake diagrams, so nothing unpicklable crosses processes.
"""

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.oracles.episode_setup import RolloutConfig
from w2s_drake.oracles.grasp_episode import run_grasp_oracle_episode
from w2s_drake.oracles.place_episode import run_place_oracle_episode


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
    episode: scene, start and sensor noise."""
    config = config or RolloutConfig()
    run = run_grasp_oracle_episode if spec.task == "grasp" else run_place_oracle_episode
    return run(spec, config, video_path=video_path, policy=policy)
