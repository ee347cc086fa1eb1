"""A trained affordance checkpoint judged on a held-out rollout dataset: loss,
AUROC, accuracy, the top-scored start's real success against the mean start's per
scene, overall and per env type, and a reliability plot.

    w2s eval-affordance --checkpoint models/affordance/grasp_cpu \
        --data ~/w2s_data/rollouts_grasp_test --out ~/w2s_data/eval/affordance_test
"""

import json
from pathlib import Path

import numpy as np

from w2s_drake.affordance.affordance_model import probability
from w2s_drake.affordance.metrics import auroc, calibration, top_start_success
from w2s_drake.affordance.network import AffordanceNetwork
from w2s_drake.affordance.training import (
    AffordanceTrainConfig,
    predict,
    read_scene_samples,
)
from w2s_drake.fileio import atomic_write_text
from w2s_drake.learning import checkpoint as ckpt


def _figures(logits, labels, scene) -> dict:
    top = top_start_success(logits, labels, scene)
    return {
        "rollouts": int(len(labels)),
        "positives": int(labels.sum()),
        "auroc": auroc(logits, labels > 0.5),
        "accuracy": float(np.mean((logits > 0) == (labels > 0.5))),
        "top_start_success": top["top_start_success"],
        "mean_start_success": top["mean_start_success"],
        "scenes": top["scenes"],
    }


def evaluate_checkpoint(
    checkpoint: Path,
    data: list[str],
    out: Path,
    *,
    weights: str = "best",
    samples=None,
) -> dict:
    """Writes ``out/summary.json`` (overall, per env type, calibration table) and
    ``out/reliability.png``; returns the summary. ``samples`` (SceneSample list)
    replaces reading ``data`` (tests)."""
    checkpoint = Path(checkpoint).expanduser()
    config = ckpt.load_config(checkpoint, AffordanceTrainConfig)
    network = AffordanceNetwork(config.network)
    name = ckpt.BEST_WEIGHTS if weights == "best" else ckpt.WEIGHTS
    ckpt.load_weights(checkpoint / name, network)
    if samples is None:
        samples = read_scene_samples(data, config.task, config.network)
    if not samples:
        raise ValueError(f"no scenes in {data}")
    env_types = [s.env_type for s in samples]
    logits = predict(network, samples)
    labels = np.concatenate([s.labels for s in samples])
    scene = np.concatenate([np.full(len(s.q), i) for i, s in enumerate(samples)])
    env = np.concatenate(
        [np.full(len(s.q), e) for s, e in zip(samples, env_types, strict=True)]
    )
    summary = {
        "checkpoint": str(checkpoint),
        "weights": weights,
        "data": list(data),
        "overall": _figures(logits, labels, scene),
        "by_env_type": {
            str(e): _figures(logits[env == e], labels[env == e], scene[env == e])
            for e in sorted(set(env_types))
        },
        "calibration": calibration(probability(logits), labels, bins=10),
    }
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "summary.json", json.dumps(summary, indent=1))
    _reliability_plot(summary["calibration"], out / "reliability.png")
    return summary


def _reliability_plot(table: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4, 4))
    ax.plot([0, 1], [0, 1], "k--", lw=1, label="calibrated")
    rows = [r for r in table if r["count"]]
    ax.plot(
        [r["predicted"] for r in rows],
        [r["observed"] for r in rows],
        "o-",
        label="model",
    )
    for r in rows:
        ax.annotate(str(r["count"]), (r["predicted"], r["observed"]), fontsize=7)
    ax.set(xlabel="predicted success", ylabel="observed success", xlim=(0, 1))
    ax.set_ylim(0, 1)
    ax.legend(loc="upper left")
    fig.tight_layout()
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    tmp.replace(path)
