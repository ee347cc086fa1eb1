"""Videos of an evaluation's episodes, from its directory alone: any result
replayed (``replay``: the run's settings and the scene rebuilt, the episode run
again with the same seed, filmed), and the chosen episodes of issue 17 filmed
(``film``: a success and a failure per method in env types 3 and 6).

A replay runs the episode again rather than reading a recording: it is the same
scene, start chooser, seed and weights (refused if the weights changed since the
run), but the planner's time limit is wall-clock, so on a busy machine a replay
can differ from the recorded row; both outcomes are reported side by side.
"""

import dataclasses as dc
from pathlib import Path

from w2s_drake.evaluation.method_episode import parse_key
from w2s_drake.evaluation.method_evaluation import (
    RESULTS,
    method_item,
    read_run_config,
)
from w2s_drake.evaluation.method_summary import (
    OUTCOMES,
    finite,
    latest_rows,
    outcome_of,
    read_results,
)
from w2s_drake.evaluation.model_checks import MODEL_DIGESTS, check_models
from w2s_drake.executor import ExecutorConfig, map_unordered, resolve
from w2s_drake.fileio import atomic_write_json

VIDEOS = "videos"
INDEX = "videos.json"
FILM_ENV_TYPES = (3, 6)


def _run_config(out: Path, methods: list[str]):
    """The run's config, its models checked for ``methods`` (the episodes to run
    again) and unchanged since the run."""
    config = read_run_config(out)
    if config is None:
        raise ValueError(f"{out}: no evaluation here (no run_config.yaml)")
    checked = check_models(dc.replace(config, out=str(out), methods=methods))
    for name in ("skill_weights_sha256", *MODEL_DIGESTS):
        then, now = getattr(config, name), getattr(checked, name)
        if then and now and now != then:
            raise ValueError(
                f"{out}: the {name.removesuffix('_weights_sha256')} weights changed "
                "since the run (a replay would not be of these results)"
            )
    return dc.replace(config, out=str(out))


def _latest(out: Path) -> dict[str, dict]:
    rows, _, _ = read_results(Path(out) / RESULTS)
    return latest_rows(rows)


def replay(out: Path, key: str, video: Path) -> dict:
    """Runs the episode of result ``key`` again, filmed to ``video`` (.mp4).

    Returns:
        ``{"key", "recorded", "replayed", "same", "video", "row"}`` (outcomes as
        method_summary.outcome_of names them; ``row``: the replay's result row).

    Raises:
        ValueError: no evaluation in ``out``, no result ``key``, or its weights
            changed.
    """
    out, video = Path(out), Path(video)
    if video.suffix != ".mp4":
        raise ValueError(f"--video must be an .mp4 path, got {str(video)!r}")
    method, env_type, seed, episode = parse_key(key)
    latest = _latest(out)
    if key not in latest:
        sample = ", ".join(sorted(latest)[:3])
        raise ValueError(f"{out}: no result {key!r} (keys look like {sample})")
    config = _run_config(out, [method])
    video.parent.mkdir(parents=True, exist_ok=True)
    item = method_item(config, method, env_type, seed, episode, video=str(video))
    row = resolve(config.worker_fn)(item)
    atomic_write_json(video.with_suffix(".result.json"), finite(row))
    recorded, replayed = outcome_of(latest[key]), outcome_of(row)
    return {
        "key": key,
        "recorded": recorded,
        "replayed": replayed,
        "same": recorded == replayed,
        "video": str(video),
        "row": row,
    }


def chosen_episodes(
    latest: dict[str, dict], env_types=FILM_ENV_TYPES
) -> list[tuple[str, str]]:
    """(key, "success" or "failure") to film: per method and env type, the first
    success and the first failure by (seed, episode); scenes that could not be
    generated and errors are not episodes to film."""
    chosen = []
    rows = sorted(
        (r for r in latest.values() if outcome_of(r) in OUTCOMES),
        key=lambda r: (r["method"], r["env_type"], r["seed"], r["episode"]),
    )
    seen = set()
    for row in rows:
        if int(row["env_type"]) not in env_types:
            continue
        kind = "success" if row["success"] else "failure"
        group = (row["method"], row["env_type"], kind)
        if group not in seen:
            seen.add(group)
            chosen.append((row["key"], kind))
    return chosen


def film(
    out: Path,
    *,
    env_types=FILM_ENV_TYPES,
    executor: ExecutorConfig | None = None,
    progress: bool = False,
) -> list[dict]:
    """Films the chosen episodes (``chosen_episodes``) into ``out/videos/``; writes
    and returns the index (``videos/videos.json``): key, kind, video, the recorded
    and the replayed outcome."""
    out = Path(out)
    latest = _latest(out)
    chosen = chosen_episodes(latest, env_types)
    if not chosen:
        raise ValueError(f"{out}: no episode of env types {list(env_types)} to film")
    config = _run_config(out, sorted({parse_key(k)[0] for k, _ in chosen}))
    items = []
    for key, kind in chosen:
        method, env_type, seed, episode = parse_key(key)
        name = f"{method}_env{env_type}_{kind}_seed{seed}_ep{episode}.mp4"
        video = (out / VIDEOS / name).resolve()
        items.append(
            (
                kind,
                method_item(config, method, env_type, seed, episode, video=str(video)),
            )
        )
    kinds = {item.key: kind for kind, item in items}
    (out / VIDEOS).mkdir(parents=True, exist_ok=True)
    index = []
    for item, outcome in map_unordered(
        config.worker_fn,
        [item for _, item in items],
        config=executor,
        progress=progress,
        desc="evaluation videos",
    ):
        entry = {
            "key": item.key,
            "kind": kinds[item.key],
            "video": str(Path(item.video).relative_to(out.resolve())),
            "recorded": outcome_of(latest[item.key]),
        }
        if outcome.ok:
            entry["replayed"] = outcome_of(outcome.value)
            atomic_write_json(
                Path(item.video).with_suffix(".result.json"), finite(outcome.value)
            )
        else:
            entry["replayed"] = "error"
            entry["error"] = outcome.error
        index.append(entry)
    index.sort(key=lambda e: e["key"])
    atomic_write_json(out / VIDEOS / INDEX, index)
    return index
