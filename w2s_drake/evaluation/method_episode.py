"""One episode of the method evaluation (method_evaluation.py runs the grid): the
picklable work item of one (method, env type, seed, episode), its scene (generated
once, cached, read by every method) and the worker that runs it through the
deployed pipeline and returns its result row.

Every method of a scene key (env type, seed, episode) runs the same scene from the
same initial configuration with the same episode seed: the scene's seed is
``scene_seed(run seed, env type, seed, episode)``, it is generated (and validated by
the oracle) once into ``scenes/`` and every method reads that file; a scene the
generator cannot make is recorded for every method as a ``no_scene`` row (an
outcome, not an error). The episode seed is the scene seed.

Place: the scene is generated as the place rollouts generate theirs
(pipeline.scenario_place_scene: kept only where the place oracle's check carries
the held object into the container), and the held object in the hand as that
check's run held it (HeldInHand: its grasp X_EO, the fingers' width, its points,
the container's geometry) is cached beside the scene (``.held.json``), so every
method starts with the same object in the hand at the same grasp.
"""

import dataclasses as dc
import hashlib
import json
import re
import time
from pathlib import Path

import numpy as np

from w2s_drake.affordance.rollouts import held_from_json, held_record
from w2s_drake.evaluation.method_summary import SCENE_STAGE, outcome_of
from w2s_drake.fileio import atomic_write_text, one_line
from w2s_drake.oracles.oracle_start import HeldInHand
from w2s_drake.pipeline import (
    PipelineConfig,
    PipelineScenario,
    scenario_place_scene,
    scenario_scene,
)
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.generator import GenerationError
from w2s_drake.scenes.scene_file import load_scene

WORKER_FN = "w2s_drake.evaluation.method_episode:run_evaluation_item"
KEY = re.compile(
    r"^(?P<method>[\w.-]+)/env(?P<env>\d+)/seed(?P<seed>\d+)/ep(?P<ep>\d+)$"
)
# Beside a place scene's YAML: the held object in the hand (held_record + points).
HELD_SUFFIX = ".held.json"


def scene_seed(run_seed: int, env_type: int, seed: int, episode: int) -> int:
    """The scene's (and episode's) seed: a 32-bit draw of SeedSequence(run_seed,
    (env_type, seed, episode)), like datasets.demo_run.episode_seed; it does not
    depend on the method, the task, the grid's size or the order episodes run in."""
    state = np.random.SeedSequence(
        entropy=run_seed, spawn_key=(env_type, seed, episode)
    )
    return int(state.generate_state(1, dtype=np.uint32)[0])


def make_key(method: str, env_type: int, seed: int, episode: int) -> str:
    return f"{method}/env{env_type}/seed{seed}/ep{episode}"


def parse_key(key: str) -> tuple[str, int, int, int]:
    """ "naive/env3/seed0/ep1" -> ("naive", 3, 0, 1)."""
    m = KEY.match(key)
    if m is None:
        raise ValueError(
            f"--key {key!r}: write method/envE/seedS/epK, e.g. naive/env3/seed0/ep1"
        )
    return m["method"], int(m["env"]), int(m["seed"]), int(m["ep"])


@dc.dataclass(frozen=True)
class EvaluationItem:
    """One episode of one method; picklable, for the executor's workers."""

    method: str
    env_type: int
    seed: int
    episode: int
    scene_seed: int
    task: str
    split: str
    # The method's pipeline settings (checkpoint paths absolute).
    pipeline: PipelineConfig
    # Where the scene is cached ("" : generate it, cache nothing).
    scenes_dir: str = ""
    # Film the episode to this MP4 ("" : no video).
    video: str = ""

    @property
    def key(self) -> str:
        return make_key(self.method, self.env_type, self.seed, self.episode)

    def identity(self) -> dict:
        """The fields every row of this item carries."""
        return {
            "key": self.key,
            "method": self.method,
            "env_type": self.env_type,
            "seed": self.seed,
            "episode": self.episode,
            "scene_seed": self.scene_seed,
            "task": self.task,
        }


@dc.dataclass
class EpisodeScene:
    """An item's scene as every method runs it: the scene, the held object in the
    hand (place; None for grasp) and the SHA-256 of what was read (the scene
    file's text, and for place the held object's file's after it)."""

    scene: sp.SceneSpec
    held: HeldInHand | None
    sha256: str


def _held_text(held: HeldInHand) -> str:
    record = {"held": held_record(held), "points_O": held.points_O.tolist()}
    return json.dumps(record, indent=1, sort_keys=True) + "\n"


def _held_from_text(text: str) -> HeldInHand:
    record = json.loads(text)
    return held_from_json(record["held"], record["points_O"])


def _digest(scene_text: str, held_text: str) -> str:
    return hashlib.sha256((scene_text + held_text).encode()).hexdigest()


def _scene_path(item: EvaluationItem) -> Path:
    return (
        Path(item.scenes_dir) / f"env{item.env_type}_seed{item.seed}_ep{item.episode}"
    )


def episode_scene(item: EvaluationItem) -> EpisodeScene:
    """The item's scene (and held object, place): read from ``scenes_dir`` if an
    earlier method generated it, else generated (oracle-validated) and written
    there first, so every method runs the scene as read from the same files.

    Raises:
        GenerationError: no valid scene for this seed (also when an earlier item
            found none: the reason is kept beside the scenes).
    """
    place = item.task == "place"
    if not item.scenes_dir:
        scene, held = _generate(item)
        held_text = _held_text(held) if place else ""
        return EpisodeScene(scene, held, _digest(sp.scene_to_yaml(scene), held_text))
    base = _scene_path(item)
    yaml_path, failed = base.with_suffix(".yaml"), base.with_suffix(".txt")
    held_path = base.with_suffix(HELD_SUFFIX)
    if not yaml_path.is_file() or (place and not held_path.is_file()):
        if failed.is_file():
            raise GenerationError(failed.read_text().strip())
        try:
            scene, held = _generate(item)
        except GenerationError as e:
            atomic_write_text(failed, one_line(e) + "\n")
            raise
        # Two workers may write the same (deterministic) scene: the renames are
        # atomic, the held object first, so a scene file always has its held one.
        if place:
            atomic_write_text(held_path, _held_text(held))
        sp.save_scene(scene, yaml_path)
    text = yaml_path.read_text()
    held_text = held_path.read_text() if place else ""
    held = _held_from_text(held_text) if place else None
    return EpisodeScene(load_scene(yaml_path), held, _digest(text, held_text))


def _generate(item: EvaluationItem) -> tuple[sp.SceneSpec, HeldInHand | None]:
    scenario = PipelineScenario(
        env_type=item.env_type,
        seed=item.scene_seed,
        split=item.split,
        episode_seed=item.scene_seed,
        pipeline=item.pipeline,
    )
    if item.task == "place":
        return scenario_place_scene(scenario)
    return scenario_scene(scenario), None


def run_evaluation_item(item: EvaluationItem) -> dict:
    """Runs one episode (in a worker): its scene, then the pipeline with the
    method's settings (place: the cached held object in the hand); returns the
    result row (a ``no_scene`` row where the scene cannot be generated)."""
    import torch

    from w2s_drake.pipeline import run_pipeline_episode

    # One torch thread: the machine's other core runs another episode.
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    row = item.identity()
    try:
        found = episode_scene(item)
    except GenerationError as e:
        row.update(
            success=False,
            collision=False,
            stage=SCENE_STAGE,
            failure_reason=f"no scene: {one_line(e)}",
            target="",
            scene_sha256="",
            result=None,
        )
    else:
        result = run_pipeline_episode(
            scene=found.scene,
            config=item.pipeline,
            seed=item.scene_seed,
            video_path=item.video or None,
            held=found.held,
        )
        row.update(
            success=result.success,
            collision=result.collision,
            stage=result.stage,
            failure_reason=result.failure_reason,
            target=found.scene.target.source,
            scene_sha256=found.sha256,
            result=result.to_json(),
        )
    row["outcome"] = outcome_of(row)
    row["wall_s"] = round(time.perf_counter() - t0, 3)
    return row


def error_row(item: EvaluationItem, error: str, seconds: float) -> dict:
    """The row of an item whose worker raised or died: not an outcome."""
    return {
        **item.identity(),
        "success": False,
        "collision": False,
        "stage": "",
        "failure_reason": f"error: {error}",
        "outcome": "error",
        "error": True,
        "wall_s": round(seconds, 3),
    }
