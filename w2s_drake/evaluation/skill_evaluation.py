"""A learnt skill against the oracle, on the same close-proximity episodes.

``evaluate_skill(config)`` runs ``episodes`` open-scene episodes (seeded as
``w2s demos`` seeds them, objects from ``split``, by default the test objects no
skill saw in training) with the learnt policy, and, unless ``oracle`` is off, the
scripted oracle on exactly the same episodes: same scene, start and sensor noise.
Outcomes follow DESIGN §5 (evaluation/outcome.py). With ``approach_band`` every
episode chooses its grasp (place: its start) in that band
(oracles/approach_bands.py), or with "all" in the three bands in equal shares as
``w2s demos --approach-bands`` assigns them; the summary then reports each
policy's rates per band.

Before any episode runs (and before ``out`` is touched), the learnt policy is loaded
and checked in this process (skills.bc_policy.check_policy: its task, config,
normalisation and weights): a broken checkpoint is an error, never a measured 0 %.

One work item (``EpisodeItem``) is one episode: its worker runs the oracle first,
then the learnt policy, so the learnt episode reads the oracle's grasp verdicts of
the same scene from the on-disk cache (oracles/grasp_validation.py) and validates
nothing new; both rows are written together once the item is done.

Results go to ``out``: ``config.yaml``, ``results.jsonl`` (one line per finished
episode and policy, appended and fsynced; a rerun of the same config resumes after
the last complete line and runs only the (episode, policy) halves without a row),
``summary.json`` (rates, failure reasons, per category) and
``success_by_category.png``. An episode whose function raised (or whose worker
died) is an *error*, not a failure: its row says ``"error": true``, it is left out
of the rates (``errors`` counts it) and a rerun runs it again.
"""

import dataclasses as dc
import functools
import hashlib
import json
import math
import os
import time
from collections import Counter, defaultdict
from pathlib import Path
from typing import Optional

from pydrake.common.yaml import yaml_dump_typed

from w2s_drake.datasets.demo_run import band_sequence, episode_seed
from w2s_drake.datasets.episode import APPROACH_BANDS, TASKS, EpisodeSpec
from w2s_drake.executor import (
    ExecutorConfig,
    Outcome,
    call_caught,
    map_unordered,
    resolve,
)
from w2s_drake.fileio import (
    atomic_write,
    atomic_write_json,
    atomic_write_text,
    load_yaml_typed,
    output_directory,
)
from w2s_drake.scenes.user_object import UserObject

RESULTS = "results.jsonl"
SUMMARY = "summary.json"
PLOT = "success_by_category.png"
CONFIG = "config.yaml"
EPISODE_FN = "w2s_drake.evaluation.skill_evaluation:run_eval_item"
# What the executor runs: one episode, both policies (calls the episode_fn).
ITEM_FN = "w2s_drake.evaluation.skill_evaluation:run_episode_item"
# Fields that must agree for a directory to be resumed.
IDENTITY = (
    "task",
    "checkpoint",
    "weights",
    "gripper_logit_offset",
    "seed",
    "split",
    "episode_fn",
    "target_object",
    "container_object",
    "approach_band",
)


@dc.dataclass
class SkillEvalConfig:
    """One evaluation run. Round-trips through YAML (config.yaml)."""

    # "grasp" or "place".
    task: str = "grasp"
    # The learnt skill's checkpoint directory (w2s train-skill --out).
    checkpoint: str = ""
    # "best" (lowest validation loss) or "last" weights.
    weights: str = "best"
    # Episodes (indices 0..episodes-1, seeds episode_seed(seed, i)).
    episodes: int = 200
    seed: int = 0
    # Object split: "test" (never trained on), "val" or "train".
    split: str = "test"
    # Lowers the learnt skill's gripper logit (None: the checkpoint's own setting,
    # bc_checkpoint.GRIPPER).
    gripper_logit_offset: Optional[float] = None
    # Also run the oracle on the same episodes.
    oracle: bool = True
    out: str = "out/eval"
    executor: ExecutorConfig = dc.field(default_factory=ExecutorConfig)
    # "module:function" taking an EvalItem and returning a result row (one
    # episode of one policy; run_episode_item calls it for each policy in turn).
    episode_fn: str = EPISODE_FN
    # A user's own object instead of library ones (``split`` then only names the
    # run): the target (grasp) or the held object (place), and the container
    # (place). Both policies run on it in the same episodes.
    target_object: Optional[UserObject] = None
    container_object: Optional[UserObject] = None
    # Approach band of every episode (datasets.episode.APPROACH_BANDS), "all" for
    # the three in equal shares, "" for the open episodes' own choice.
    approach_band: str = ""

    def __post_init__(self):
        if self.task not in TASKS:
            raise ValueError(f"task {self.task!r} is not one of {TASKS}")
        if self.weights not in ("best", "last"):
            raise ValueError(f"weights must be best or last, got {self.weights!r}")
        if not isinstance(self.episodes, int) or self.episodes < 1:
            raise ValueError(f"episodes must be >= 1, got {self.episodes!r}")
        if self.split not in ("train", "val", "test"):
            raise ValueError(f"split {self.split!r} is not train, val or test")
        bands = ("", "all", *APPROACH_BANDS)
        if self.approach_band not in bands:
            raise ValueError(
                f"approach_band {self.approach_band!r} is not one of "
                f"{', '.join(bands[1:])} (or empty)"
            )
        offset = self.gripper_logit_offset
        if offset is not None and not math.isfinite(offset):
            raise ValueError(f"gripper_logit_offset must be finite, got {offset!r}")
        if self.container_object is not None and self.task != "place":
            raise ValueError("container_object: only the place task has a container")

    def user_objects(self) -> list[tuple[str, UserObject]]:
        """(field, object) of the user's objects given."""
        pairs = [("target_object", self.target_object)]
        pairs.append(("container_object", self.container_object))
        return [(field, obj) for field, obj in pairs if obj is not None]


@dc.dataclass(frozen=True)
class EvalItem:
    """One episode for one policy; picklable, for the executor."""

    spec: EpisodeSpec
    # The learnt skill's directory, or None for the oracle.
    checkpoint: Optional[str]
    weights: str = "best"
    gripper_logit_offset: Optional[float] = None

    @property
    def policy_name(self) -> str:
        return "oracle" if self.checkpoint is None else "learnt"


@dc.dataclass(frozen=True)
class EpisodeItem:
    """One episode's work item: its EvalItems still to run (the oracle's first,
    all of the same spec) and the function that runs each; picklable."""

    halves: tuple[EvalItem, ...]
    episode_fn: str = EPISODE_FN

    @property
    def spec(self) -> EpisodeSpec:
        return self.halves[0].spec


def error_row(item: EvalItem, outcome: Outcome) -> dict:
    """The row of an EvalItem whose episode ended in an error (``outcome``)."""
    return {
        "index": item.spec.index,
        "seed": item.spec.seed,
        "policy": item.policy_name,
        "success": False,
        "collision": False,
        "failure_reason": f"error: {outcome.error}",
        "object_source": "",
        "approach_band": item.spec.approach_band,
        "num_steps": 0,
        "wall_s": outcome.seconds,
        "error": True,
    }


def run_episode_item(item: EpisodeItem) -> list[dict]:
    """Runs one episode's halves in turn in this process (in a worker), the oracle
    first, so that the learnt policy's episode reads back the grasp verdicts that
    the oracle's wrote to the cache; returns their rows in that order. A half that
    raises gets an error row and the next half still runs."""
    fn = resolve(item.episode_fn)
    rows = []
    for half in item.halves:
        outcome = call_caught(fn, half)
        rows.append(outcome.value if outcome.ok else error_row(half, outcome))
    return rows


@functools.lru_cache(maxsize=4)
def _learnt_policy(checkpoint: str, weights: str, offset: Optional[float]):
    from w2s_drake.skills.bc_policy import BCSkillPolicy

    # One torch thread: the worker's other core runs another episode.
    return BCSkillPolicy(
        Path(checkpoint), weights=weights, num_threads=1, gripper_logit_offset=offset
    )


def run_eval_item(item: EvalItem) -> dict:
    """Runs one episode (in a worker); returns its outcome as a JSON-able dict."""
    from w2s_drake.oracles.oracle_episode import run_oracle_episode

    t0 = time.perf_counter()
    policy = None
    if item.checkpoint is not None:
        policy = _learnt_policy(
            item.checkpoint, item.weights, item.gripper_logit_offset
        )
        if policy.task != item.spec.task:
            raise ValueError(
                f"{item.checkpoint} is a {policy.task} skill, not {item.spec.task}"
            )
    record = run_oracle_episode(item.spec, policy=policy)
    return {
        "index": item.spec.index,
        "seed": item.spec.seed,
        "policy": item.policy_name,
        "success": record.success,
        "collision": record.collision,
        "failure_reason": record.failure_reason,
        "object_source": record.object_source,
        "approach_band": item.spec.approach_band,
        "num_steps": record.num_steps,
        "wall_s": time.perf_counter() - t0,
    }


def approach_bands(config: SkillEvalConfig) -> list[str]:
    """The approach band of each episode ("" without bands)."""
    if config.approach_band == "all":
        thirds = dict.fromkeys(APPROACH_BANDS, 1.0)
        return band_sequence(thirds, config.episodes)
    return [config.approach_band] * config.episodes


def _items(config: SkillEvalConfig) -> list[EvalItem]:
    """Every (episode, policy) of ``config``, episode by episode, the oracle's
    first."""
    items = []
    bands = approach_bands(config)
    for i in range(config.episodes):
        spec = EpisodeSpec(
            task=config.task,
            index=i,
            seed=episode_seed(config.seed, i),
            split=config.split,
            target_object=config.target_object,
            container_object=config.container_object,
            approach_band=bands[i],
        )
        if config.oracle:
            items.append(EvalItem(spec, None, config.weights))
        items.append(
            EvalItem(
                spec,
                str(config.checkpoint),
                config.weights,
                config.gripper_logit_offset,
            )
        )
    return items


def episode_items(config: SkillEvalConfig, done: set) -> list[EpisodeItem]:
    """One work item per episode with a (index, policy) half not in ``done``,
    holding only those halves (a resumed pair runs only its missing half)."""
    todo: dict[int, list[EvalItem]] = {}
    for item in _items(config):
        if (item.spec.index, item.policy_name) not in done:
            todo.setdefault(item.spec.index, []).append(item)
    return [EpisodeItem(tuple(halves), config.episode_fn) for halves in todo.values()]


def is_error(row: dict) -> bool:
    """Whether a result row records an error (the episode did not run to an
    outcome) rather than an outcome; rows written before the ``error`` flag existed
    say so by a failure reason starting "error:"."""
    return bool(
        row.get("error", str(row.get("failure_reason", "")).startswith("error:"))
    )


def _read_results(path: Path) -> list[dict]:
    """The complete lines of results.jsonl (a torn last line is dropped)."""
    if not path.is_file():
        return []
    rows = []
    for line in path.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            break
    return rows


WEIGHTS_DIGEST = "weights.sha256"


def weights_digest(config: SkillEvalConfig) -> str:
    """SHA-256 of the weights file evaluated: a checkpoint directory trained further
    is another policy, and its results must not mix with the earlier ones."""
    name = {"best": "best_weights.safetensors", "last": "weights.safetensors"}
    path = Path(config.checkpoint) / name[config.weights]
    if not path.is_file():
        raise ValueError(f"checkpoint {config.checkpoint!r}: no {path.name}")
    return hashlib.sha256(path.read_bytes()).hexdigest()


def check_learnt_policy(config: SkillEvalConfig) -> None:
    """Loads the learnt policy here, as a worker would, and checks it (see
    skills.bc_policy.check_policy); raises CheckpointError (a ValueError)."""
    from w2s_drake.skills.bc_policy import check_policy

    check_policy(Path(config.checkpoint), task=config.task, weights=config.weights)


def _with_offset(config: SkillEvalConfig) -> SkillEvalConfig:
    """config with gripper_logit_offset None replaced by the checkpoint's own."""
    if config.gripper_logit_offset is not None:
        return config
    from w2s_drake.learning.checkpoint import gripper_logit_offset

    offset = gripper_logit_offset(Path(config.checkpoint))
    return dc.replace(config, gripper_logit_offset=offset)


def _check_resumable(config: SkillEvalConfig, out: Path, digest: str) -> None:
    digest_path = out / WEIGHTS_DIGEST
    if digest_path.is_file() and digest_path.read_text().strip() != digest:
        raise ValueError(
            f"{out} holds results of other weights than {config.checkpoint}'s "
            "current ones (trained further since?): use another --out"
        )
    path = out / CONFIG
    if not path.is_file():
        return
    # A config.yaml written before the offset existed ran the checkpoint's own.
    old = _with_offset(load_yaml_typed(SkillEvalConfig, path=path))
    for name in IDENTITY:
        if getattr(old, name) != getattr(config, name):
            raise ValueError(
                f"{out} holds an evaluation with {name}={getattr(old, name)!r}, not "
                f"{getattr(config, name)!r}: use another --out or the same settings"
            )


def evaluate_skill(config: SkillEvalConfig, *, progress: bool = False) -> dict:
    """Runs (or resumes) the evaluation; writes and returns the summary.

    Raises:
        ValueError: (CheckpointError) the checkpoint cannot be loaded or is not a
            ``config.task`` skill; (MeshError) a user object cannot be used;
            ``out`` is a file or holds another evaluation. Nothing is written then.
    """
    # Checked here, not in __post_init__: yaml_load_typed builds a default first.
    if not (Path(config.checkpoint) / "config.yaml").is_file():
        raise ValueError(
            f"checkpoint {config.checkpoint!r} is not a skill checkpoint directory "
            "(no config.yaml; train one with w2s train-skill)"
        )
    check_learnt_policy(config)
    # A user's mesh that cannot be used is an error now, not in every episode.
    for field, obj in config.user_objects():
        obj.prepare(field=field)
    digest = weights_digest(config)
    # Resolved here, so config.yaml says which offset the results are of.
    config = _with_offset(config)
    out = Path(config.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r}: is a file, not a directory")
    _check_resumable(config, out, digest)
    out = output_directory(out)
    atomic_write_text(out / CONFIG, yaml_dump_typed(config))
    atomic_write_text(out / WEIGHTS_DIGEST, digest + "\n")
    results_path = out / RESULTS
    rows = _read_results(results_path)
    # Rewrite without a torn tail before appending.
    atomic_write_text(results_path, "".join(json.dumps(r) + "\n" for r in rows))
    done = {(r["index"], r["policy"]) for r in rows if not is_error(r)}
    todo = episode_items(config, done)
    resolve(config.episode_fn)  # a bad path fails here, not in every episode
    with results_path.open("a") as f:
        for item, outcome in map_unordered(
            ITEM_FN,
            todo,
            config=config.executor,
            progress=progress,
            desc=f"{config.task} evaluation",
        ):
            if outcome.ok:
                new = outcome.value
            else:  # the worker died (or the item failed outside run_episode_item)
                new = [error_row(half, outcome) for half in item.halves]
            # Both rows in one write: an interruption leaves none, the oracle's
            # (and at most a torn tail, dropped on resume) or both.
            f.write("".join(json.dumps(row) + "\n" for row in new))
            f.flush()
            os.fsync(f.fileno())
            rows.extend(new)
    summary = summarise(rows, config, digest)
    atomic_write_json(out / SUMMARY, summary)
    plot_by_category(summary, out / PLOT)
    return summary


def _category(source: str) -> str:
    """The held or target object's category ("bolt/8/0" -> "bolt"; place episodes
    "bolt/8/0->bowl/9/0" -> "bowl", the container being what varies)."""
    part = source.split("->")[-1] if source else ""
    return part.split("/")[0] if part else "(setup failed)"


def summarise(rows: list[dict], config: SkillEvalConfig, digest: str) -> dict:
    """Rates per policy over the episodes of ``config`` (latest outcome per episode).

    Errors are not outcomes: an episode with only error rows counts in ``errors``,
    not in ``episodes`` or any rate.
    """
    mine_rows = [r for r in rows if r["index"] < config.episodes]
    latest = {(r["index"], r["policy"]): r for r in mine_rows if not is_error(r)}
    errored = {(r["index"], r["policy"]) for r in mine_rows if is_error(r)}
    errored -= set(latest)
    summary = {"task": config.task, "split": config.split, "seed": config.seed}
    summary["checkpoint"] = config.checkpoint
    summary["weights_sha256"] = digest
    for name in ("learnt", "oracle"):
        mine = [r for (i, p), r in sorted(latest.items()) if p == name]
        errors = sum(p == name for _, p in errored)
        if not mine:
            if errors:
                summary[name] = {"episodes": 0, "errors": errors}
            continue
        reasons = Counter(
            r["failure_reason"].split(":")[0] for r in mine if not r["success"]
        )
        per_category = defaultdict(lambda: [0, 0])
        per_band = defaultdict(lambda: [0, 0])
        for r in mine:
            per_category[_category(r["object_source"])][0] += int(r["success"])
            per_category[_category(r["object_source"])][1] += 1
            if r.get("approach_band"):
                per_band[r["approach_band"]][0] += int(r["success"])
                per_band[r["approach_band"]][1] += 1
        summary[name] = {
            "episodes": len(mine),
            "errors": errors,
            "succeeded": sum(r["success"] for r in mine),
            "success_rate": sum(r["success"] for r in mine) / len(mine),
            "collisions": sum(r["collision"] for r in mine),
            "failure_reasons": dict(reasons.most_common()),
            "per_category": {k: v for k, v in sorted(per_category.items())},
        }
        if per_band:
            # [succeeded, episodes] per approach band, in APPROACH_BANDS order.
            summary[name]["per_band"] = {
                b: per_band[b] for b in APPROACH_BANDS if b in per_band
            }
    if all("succeeded" in summary.get(name, {}) for name in ("learnt", "oracle")):
        both = [
            (latest[(i, "learnt")]["success"], latest[(i, "oracle")]["success"])
            for (i, p) in latest
            if p == "learnt" and (i, "oracle") in latest
        ]
        summary["paired"] = {
            "both": sum(a and b for a, b in both),
            "learnt_only": sum(a and not b for a, b in both),
            "oracle_only": sum(b and not a for a, b in both),
            "neither": sum(not a and not b for a, b in both),
        }
    return summary


def plot_by_category(summary: dict, path: Path) -> None:
    """Bar chart of the success rate per object category, learnt vs oracle."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [n for n in ("learnt", "oracle") if "per_category" in summary.get(n, {})]
    if not names:
        return  # every episode so far ended in an error: nothing to plot
    categories = sorted(set().union(*(summary[n]["per_category"] for n in names)))
    fig, ax = plt.subplots(figsize=(max(6.0, 0.28 * len(categories) + 2), 3.6))
    width = 0.8 / len(names)
    for k, name in enumerate(names):
        per = summary[name]["per_category"]
        rates = [per[c][0] / per[c][1] if c in per else 0.0 for c in categories]
        xs = [i + (k - (len(names) - 1) / 2) * width for i in range(len(categories))]
        label = f"{name} ({100 * summary[name]['success_rate']:.1f}%)"
        ax.bar(xs, rates, width=width, label=label)
    ax.set_xticks(range(len(categories)))
    ax.set_xticklabels(categories, rotation=75, fontsize=7)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate")
    ax.set_title(
        f"{summary['task']} on {summary['split']} objects, "
        f"{summary[names[0]]['episodes']} episodes"
    )
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=120))
    plt.close(fig)
