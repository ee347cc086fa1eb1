"""The method evaluation's numbers and plots, from its results.jsonl alone.

``summarise(rows)`` gives, per method and env type, the success rate of each seed,
their mean and standard deviation over the seeds, and the failures by what went
wrong (``OUTCOMES``); ``plot_figures(summary, plots_dir)`` draws them in the style
of the seed's Figures 2-4 (success rate against env type, the mean over seeds with
std error bars, one line per method).

A row's outcome is read from its ``success``, ``collision`` and ``stage`` fields
(``outcome_of``), so a hand-written or older results file summarises the same way.
Two kinds of row are not outcomes of a method and stay out of the rates: a scene
the generator could not make (``no_scene``: the same for every method, counted) and
an episode whose worker raised (``error``: counted; a rerun runs it again).
"""

import json
import math
from collections import Counter
from pathlib import Path

import numpy as np

from w2s_drake.evaluation.methods import FIGURES, METHODS
from w2s_drake.fileio import atomic_write

# What became of an episode; all but "success" are failures, by stage.
OUTCOMES = (
    "success",
    # observe / know / choose: no visible target, no start sampled or optimised.
    "no_start",
    "reach_failed",
    "collision_reach",
    "skill_failed",
    "collision_skill",
)
# Not outcomes of the method: left out of the rates, counted.
NOT_COUNTED = ("no_scene", "error")
# The stage a row names when its scene could not be generated.
SCENE_STAGE = "scene"


def is_error(row: dict) -> bool:
    """Whether the row records a worker error rather than an outcome."""
    return bool(row.get("error", False))


def outcome_of(row: dict) -> str:
    """The row's outcome: one of OUTCOMES or NOT_COUNTED.

    Raises:
        ValueError: a failed row names no stage the pipeline has.
    """
    if is_error(row):
        return "error"
    if row.get("stage") == SCENE_STAGE:
        return "no_scene"
    if row["success"]:
        return "success"
    stage = row.get("stage", "")
    if stage in ("observe", "know", "choose"):
        return "no_start"
    if stage in ("reach", "skill"):
        return f"collision_{stage}" if row["collision"] else f"{stage}_failed"
    raise ValueError(f"result {row.get('key', '?')}: unknown stage {stage!r}")


def latest_rows(rows: list[dict]) -> dict[str, dict]:
    """The latest row per key, an outcome preferred to an error (a rerun's outcome
    replaces the error row before it; an error never replaces an outcome)."""
    latest: dict[str, dict] = {}
    for row in rows:
        old = latest.get(row["key"])
        if old is None or is_error(old) or not is_error(row):
            latest[row["key"]] = row
    return latest


def _std(rates: list[float]) -> float:
    # Sample standard deviation over the seeds (0 for a single seed).
    return float(np.std(rates, ddof=1)) if len(rates) > 1 else 0.0


def summarise(rows: list[dict]) -> dict:
    """The summary of result rows (latest per key; see the module docstring).

    Returns:
        ``{"episodes", "no_scene", "errors", "std_ddof", "methods": {method:
        {"label", "env_types": {env: {"per_seed": {seed: {"episodes",
        "successes", "success_rate"}}, "mean", "std", "seeds", "episodes",
        "successes", "no_scene", "errors", "failures": {outcome: n}}},
        "overall": {...}}}}``; a seed whose episodes were all no_scene or errors
        has no rate and is left out of the mean. JSON keys are strings.
    """
    latest = latest_rows(rows)
    groups: dict[str, dict[int, list[dict]]] = {}
    for row in latest.values():
        groups.setdefault(row["method"], {}).setdefault(int(row["env_type"]), [])
        groups[row["method"]][int(row["env_type"])].append(row)
    methods = {}
    for method in sorted(groups, key=_method_order):
        per_env = {}
        for env_type in sorted(groups[method]):
            per_env[str(env_type)] = _cell(groups[method][env_type])
        counted = [r for env in groups[method].values() for r in env]
        overall = _cell(counted)
        overall.pop("per_seed")
        methods[method] = {
            "label": METHODS[method].label if method in METHODS else method,
            "env_types": per_env,
            "overall": overall,
        }
    outcomes = Counter(outcome_of(r) for r in latest.values())
    return {
        "episodes": sum(v for k, v in outcomes.items() if k in OUTCOMES),
        "no_scene": outcomes["no_scene"],
        "errors": outcomes["error"],
        "std_ddof": 1,
        "methods": methods,
    }


def _method_order(name: str) -> tuple:
    order = list(METHODS)
    return (order.index(name) if name in order else len(order), name)


def _cell(rows: list[dict]) -> dict:
    """One method and env type: rates per seed, mean and std over seeds, failures."""
    outcomes = Counter(outcome_of(r) for r in rows)
    per_seed = {}
    for seed in sorted({int(r["seed"]) for r in rows}):
        counted = [
            r for r in rows if int(r["seed"]) == seed and outcome_of(r) in OUTCOMES
        ]
        if counted:
            successes = sum(outcome_of(r) == "success" for r in counted)
            per_seed[str(seed)] = {
                "episodes": len(counted),
                "successes": successes,
                "success_rate": successes / len(counted),
            }
    rates = [s["success_rate"] for s in per_seed.values()]
    return {
        "per_seed": per_seed,
        "mean": float(np.mean(rates)) if rates else None,
        "std": _std(rates) if rates else None,
        "seeds": len(rates),
        "episodes": sum(outcomes[k] for k in OUTCOMES),
        "successes": outcomes["success"],
        "no_scene": outcomes["no_scene"],
        "errors": outcomes["error"],
        "failures": {k: outcomes[k] for k in OUTCOMES[1:]},
    }


def read_results(path: Path) -> tuple[list[dict], list[str], bool]:
    """The rows of a results.jsonl, their lines as written, and whether its last
    line was torn (a kill mid-write: it is left out; a resumed run rewrites the
    file without it and runs that episode again). No file: no rows.

    Raises:
        ValueError: a line other than the last is not a JSON object with a key
            (the file was edited or damaged: nothing is guessed).
    """
    path = Path(path)
    if not path.is_file():
        return [], [], False
    lines = path.read_text().splitlines()
    rows, kept, torn = [], [], False
    for i, line in enumerate(lines):
        try:
            row = json.loads(line)
            if not isinstance(row, dict) or "key" not in row:
                raise ValueError("not a result")
        except ValueError:
            if i == len(lines) - 1:
                torn = True
                break
            raise ValueError(
                f"{path}: line {i + 1} is not a result row (damaged? move the file "
                "away or fix that line)"
            ) from None
        rows.append(row)
        kept.append(line)
    return rows, kept, torn


# -------------------------------------------------------------------------- plots


def _figure_methods(summary: dict) -> dict[str, list[str]]:
    """Plot file stem -> methods drawn: every method in one plot, then each of the
    seed's figures where a method it compares with ours has results."""
    present = list(summary["methods"])
    plots = {"success_by_env_type": present}
    ours = [m for m in present if m in METHODS and METHODS[m].ours]
    for figure in FIGURES:
        others = [m for m in present if m in METHODS and figure in METHODS[m].figures]
        if others:
            plots[figure] = ours + others
    return plots


def plot_figures(summary: dict, plots_dir: Path) -> list[Path]:
    """Writes the plots of ``summary`` as PNG under ``plots_dir``; returns them.

    ``success_by_env_type.png`` (every method), one per seed's figure with
    results (``fig3_baselines.png``, ...), and ``failures_by_stage.png``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for stem, methods in _figure_methods(summary).items():
        fig, ax = plt.subplots(figsize=(6.0, 3.8))
        for k, method in enumerate(methods):
            cells = summary["methods"][method]["env_types"]
            envs = [int(e) for e, c in cells.items() if c["mean"] is not None]
            means = [cells[str(e)]["mean"] for e in envs]
            stds = [cells[str(e)]["std"] for e in envs]
            # Offset the lines a little so error bars do not hide one another.
            xs = [e + 0.04 * (k - (len(methods) - 1) / 2) for e in envs]
            ax.errorbar(
                xs,
                means,
                yerr=stds,
                marker="o",
                capsize=3,
                label=summary["methods"][method]["label"],
            )
        ax.set_xticks(range(1, 7))
        ax.set_xlim(0.6, 6.4)
        ax.set_ylim(-0.02, 1.05)
        ax.set_xlabel("environment type")
        ax.set_ylabel("success rate")
        seeds = max(
            (
                c["seeds"]
                for m in methods
                for c in summary["methods"][m]["env_types"].values()
            ),
            default=0,
        )
        title = FIGURES.get(stem, "success rate by environment type")
        ax.set_title(f"{title}\nmean over {seeds} seeds, std error bars", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower left")
        fig.tight_layout()
        path = Path(plots_dir) / f"{stem}.png"
        _save(fig, path)
        written.append(path)
    written.append(_plot_failures(summary, Path(plots_dir) / "failures_by_stage.png"))
    return written


def _plot_failures(summary: dict, path: Path) -> Path:
    """Stacked bars: each method's outcomes per env type (shares of episodes)."""
    import matplotlib.pyplot as plt

    methods = list(summary["methods"])
    envs = sorted({int(e) for m in methods for e in summary["methods"][m]["env_types"]})
    fig, ax = plt.subplots(figsize=(max(6.0, 0.35 * len(methods) * len(envs) + 2), 4))
    width = 0.8 / max(1, len(methods))
    colours = plt.get_cmap("tab10")
    for k, method in enumerate(methods):
        cells = summary["methods"][method]["env_types"]
        xs = [e + (k - (len(methods) - 1) / 2) * width for e in envs]
        bottom = np.zeros(len(envs))
        for j, outcome in enumerate(OUTCOMES):
            counts = []
            for e in envs:
                cell = cells.get(str(e))
                n = cell["episodes"] if cell else 0
                value = cell["successes"] if outcome == "success" else None
                if cell and value is None:
                    value = cell["failures"][outcome]
                counts.append(value / n if n else 0.0)
            ax.bar(
                xs,
                counts,
                width=width * 0.95,
                bottom=bottom,
                color=colours(j),
                label=outcome.replace("_", " ") if k == 0 else None,
            )
            bottom += counts
        for x in xs:
            ax.text(x, 1.01, str(k + 1), ha="center", fontsize=6)
    ax.set_xticks(envs)
    ax.set_xlabel(
        "environment type (bars: "
        + ", ".join(f"{k + 1} {m}" for k, m in enumerate(methods))
        + ")",
        fontsize=8,
    )
    ax.set_ylabel("share of episodes")
    ax.set_ylim(0, 1.08)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    _save(fig, path)
    return path


def _save(fig, path: Path) -> None:
    import matplotlib.pyplot as plt

    atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=120))
    plt.close(fig)


def write_summary(out: Path, rows: list[dict]) -> dict:
    """summary.json and plots/*.png in ``out`` from ``rows``; returns the summary."""
    from w2s_drake.fileio import atomic_write_json

    summary = summarise(rows)
    atomic_write_json(Path(out) / "summary.json", summary)
    if summary["methods"]:
        plot_figures(summary, Path(out) / "plots")
    return summary


def format_table(summary: dict) -> str:
    """A text table: method x env type, mean ± std (seeds), for the terminal."""
    methods = summary["methods"]
    envs = sorted({int(e) for m in methods.values() for e in m["env_types"]})
    width = max([len(m) for m in methods] + [6])
    lines = [
        f"{'method':{width}s} " + " ".join(f"{'env ' + str(e):>13s}" for e in envs)
    ]
    for name, m in methods.items():
        cells = []
        for e in envs:
            c = m["env_types"].get(str(e))
            if c is None or c["mean"] is None:
                cells.append(f"{'-':>13s}")
            else:
                cells.append(f"{c['mean']:5.2f}±{c['std']:4.2f} ({c['seeds']})")
        lines.append(f"{name:{width}s} " + " ".join(cells))
    return "\n".join(lines)


def dumps_row(row: dict) -> str:
    """One results.jsonl line (no newline): compact JSON, NaN written as null."""
    return json.dumps(finite(row), separators=(",", ":"), sort_keys=True)


def finite(value):
    """``value`` (JSON-able) with NaN and infinities as None (strict JSON)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v) for v in value]
    return value
