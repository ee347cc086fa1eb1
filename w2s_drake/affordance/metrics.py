"""What the affordance model is judged by, from scores and labels alone (numpy):
AUROC, a reliability (calibration) table, and what the optimiser needs, the real
success of the top-scored start of each scene against the mean of its starts."""

import numpy as np


def auroc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the ROC curve: the probability that a random positive scores above
    a random negative (ties count half); NaN without both classes. Rank form of the
    Mann-Whitney U statistic (written out here: no scikit-learn dependency for one
    formula)."""
    scores, labels = np.asarray(scores, float), np.asarray(labels, bool)
    n_pos, n_neg = int(labels.sum()), int((~labels).sum())
    if n_pos == 0 or n_neg == 0:
        return float("nan")
    order = np.argsort(scores, kind="mergesort")
    ranks = np.empty(len(scores))
    sorted_scores = scores[order]
    # Average ranks over ties.
    _, first, counts = np.unique(sorted_scores, return_index=True, return_counts=True)
    for f, c in zip(first, counts, strict=True):
        ranks[order[f : f + c]] = f + (c + 1) / 2
    return float((ranks[labels].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg))


def calibration(
    probabilities: np.ndarray, labels: np.ndarray, bins: int = 10
) -> list[dict]:
    """Per probability bin: its range, count, mean predicted and observed success."""
    p, y = np.asarray(probabilities, float), np.asarray(labels, float)
    edges = np.linspace(0, 1, bins + 1)
    which = np.clip(np.digitize(p, edges[1:-1]), 0, bins - 1)
    out = []
    for b in range(bins):
        m = which == b
        out.append(
            {
                "low": float(edges[b]),
                "high": float(edges[b + 1]),
                "count": int(m.sum()),
                "predicted": float(p[m].mean()) if m.any() else float("nan"),
                "observed": float(y[m].mean()) if m.any() else float("nan"),
            }
        )
    return out


def top_start_success(
    scores: np.ndarray, labels: np.ndarray, scene: np.ndarray
) -> dict[str, float]:
    """Over scenes: the real success of each scene's top-scored start, and the mean
    success of all its starts (what a random start gets)."""
    scores, labels, scene = map(np.asarray, (scores, labels, scene))
    top, mean = [], []
    for s in np.unique(scene):
        m = scene == s
        top.append(float(labels[m][np.argmax(scores[m])]))
        mean.append(float(labels[m].mean()))
    return {
        "scenes": len(top),
        "top_start_success": float(np.mean(top)) if top else float("nan"),
        "mean_start_success": float(np.mean(mean)) if mean else float("nan"),
    }
