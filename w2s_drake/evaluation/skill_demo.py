"""The learnt-skill demo: the shipped grasp and place skills in open scenes, filmed.

Each skill runs one close-proximity episode, exactly as ``w2s eval-skill`` runs them
(``run_oracle_episode(spec, policy=...)``: a test object never seen in training, a
start 15-40 cm away with the wrist camera on it, the policy's actions at 30 Hz
through the shared skill execution, the DESIGN §5 outcome). The two episodes'
videos are joined into one MP4.
"""

import dataclasses as dc
import time
from pathlib import Path

import imageio.v2 as imageio

from w2s_drake.datasets.episode import EpisodeSpec
from w2s_drake.fileio import atomic_write

MODELS = Path(__file__).resolve().parents[2] / "models" / "skills"


@dc.dataclass
class SkillDemoConfig:
    """Which skills run, on which episodes."""

    # Checkpoint directories of the grasp and place skills.
    grasp_skill: str = str(MODELS / "grasp_cpu")
    place_skill: str = str(MODELS / "place_cpu")
    # Episode seeds (scene, start, sensor noise) and the object split.
    grasp_seed: int = 0
    place_seed: int = 0
    split: str = "test"
    # The skills to run, in order.
    tasks: list[str] = dc.field(default_factory=lambda: ["grasp", "place"])


@dc.dataclass
class SkillDemoEpisode:
    task: str
    object_source: str
    success: bool
    failure_reason: str
    steps: int
    wall_s: float


def run_skill_demo(
    config: SkillDemoConfig, *, video: Path | None
) -> list[SkillDemoEpisode]:
    """Runs the grasp then the place episode; writes ``video`` (MP4) if given."""
    from w2s_drake.oracles.oracle_episode import run_oracle_episode
    from w2s_drake.skills.bc_policy import check_policy

    episodes, parts = [], []
    for task in config.tasks:
        checkpoint = getattr(config, f"{task}_skill")
        seed = getattr(config, f"{task}_seed")
        if not (Path(checkpoint) / "config.yaml").is_file():
            raise FileNotFoundError(
                f"{checkpoint}: no {task} skill checkpoint (train one with "
                f"w2s train-skill --task {task}, see docs/skills.md)"
            )
        # Loaded and checked (task, config, normalisation, weights) before the
        # episode: a broken checkpoint is a one-line error, not a failed demo.
        policy = check_policy(Path(checkpoint), task=task)
        part = None
        if video is not None:
            part = video.with_name(f".{video.stem}_{task}.mp4")
        t0 = time.perf_counter()
        spec = EpisodeSpec(task=task, index=0, seed=seed, split=config.split)
        record = run_oracle_episode(
            spec, policy=policy, video_path=None if part is None else str(part)
        )
        episodes.append(
            SkillDemoEpisode(
                task=task,
                object_source=record.object_source,
                success=record.success,
                failure_reason=record.failure_reason,
                steps=record.num_steps,
                wall_s=time.perf_counter() - t0,
            )
        )
        if part is not None:
            parts.append(part)
    if video is not None:
        _join(parts, video)
    return episodes


def _join(parts: list[Path], out: Path) -> None:
    """Concatenates MP4s of the same size into ``out`` (atomically); removes them."""
    fps = imageio.get_reader(parts[0]).get_meta_data()["fps"]

    def write(tmp: Path) -> None:
        with imageio.get_writer(
            tmp, format="FFMPEG", fps=fps, macro_block_size=8
        ) as writer:
            for part in parts:
                reader = imageio.get_reader(part)
                # Iterate: the reader's length is unknown (inf) for MP4s.
                for frame in reader:
                    writer.append_data(frame)
                reader.close()

    atomic_write(out, write)
    for part in parts:
        part.unlink()
