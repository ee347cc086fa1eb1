"""The training loop shared by the skill policies (bc_training.py), the affordance
model (affordance/training.py) and the generative baseline (baselines/cvae_training.py):
what a run checks before it reads any data, the epoch loop with its progress bar,
validation each epoch, and the checkpoint directory (checkpoint.py) written after
every epoch: config.yaml, weights, best weights by a validation figure, the training
state ``--resume`` reads, metrics.json and curves.png.

The task passes in what differs: the model and optimiser it built, the function that
trains on one batch (returning metric sums), its validation, its metrics.json fields
and its curves.

Determinism: on the CPU, the same config (seed included) gives bit-identical weights,
and a run resumed at an epoch boundary the weights of one that never stopped: the
batches of epoch e are a permutation drawn from (seed, e), and the noise a batch
draws comes from a generator seeded by (seed, e), never from a global generator's
history.
"""

import dataclasses as dc
import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from w2s_drake.datasets.episode import TASKS
from w2s_drake.fileio import atomic_write
from w2s_drake.learning import checkpoint as ckpt

# A batch's metric sums, "n" the number of samples they sum over.
Sums = dict[str, float]


def check_config(config, *, counts: Sequence[str]) -> None:
    """Raises ValueError, one line naming the field, for a training config whose
    shared fields are off: ``task`` not a task, a count of ``counts`` (``epochs``,
    batch sizes) below 1, ``lr`` not > 0, ``num_threads`` < 0 (0: torch's
    setting), a ``device`` neither cpu nor cuda (its __post_init__ calls this)."""
    name = type(config).__name__
    if config.task not in TASKS:
        raise ValueError(f"{name}.task {config.task!r} not in {TASKS}")
    for count in counts:
        if getattr(config, count) < 1:
            raise ValueError(
                f"{name}.{count} must be >= 1, got {getattr(config, count)}"
            )
    if not config.lr > 0:
        raise ValueError(f"{name}.lr must be > 0, got {config.lr}")
    if not config.device.startswith(("cpu", "cuda")):
        raise ValueError(f"{name}.device {config.device!r}: not cpu or cuda")
    if config.num_threads < 0:
        raise ValueError(f"{name}.num_threads must be >= 0: {config.num_threads}")


def check_device(device: str) -> None:
    """Raises ValueError if torch cannot use ``device`` on this machine."""
    if not device.startswith("cuda"):
        return
    if not torch.cuda.is_available():
        raise ValueError(
            f"TrainConfig.device {device!r}: CUDA is not available here (torch "
            f"{torch.__version__}, CUDA build {torch.version.cuda}); use --device cpu"
        )
    index = device.partition(":")[2]
    if index and (not index.isdigit() or int(index) >= torch.cuda.device_count()):
        raise ValueError(
            f"TrainConfig.device {device!r}: this machine has "
            f"{torch.cuda.device_count()} CUDA devices"
        )


def check_out_dir(out_dir: Path, *, resume: bool) -> bool:
    """Refuses an ``out_dir`` this run must not write into; returns whether it holds
    a training state to resume.

    A directory holding any checkpoint file (weights, config, normalisation,
    gripper.json) is written into only by resuming the run whose training state
    it holds: a shipped or copied checkpoint (weights but no training state) is
    never overwritten, nor its gripper.json left applying to other weights.
    """
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"--out {str(out_dir)!r}: is a file, not a directory")
    has_state = (out_dir / ckpt.TRAINING_STATE).exists()
    present = [
        name
        for name in (*ckpt.CHECKPOINT_FILES, ckpt.GRIPPER)
        if (out_dir / name).exists()
    ]
    if has_state and not resume:
        raise ValueError(
            f"{out_dir}: holds a checkpoint; pass --resume to continue its run, or "
            "use another --out"
        )
    if present and not has_state:
        raise ValueError(
            f"{out_dir}: holds a checkpoint this run did not start "
            f"({', '.join(present)}; no {ckpt.TRAINING_STATE} to resume): "
            "use another --out"
        )
    return has_state


def ckpt_metrics(out_dir: Path) -> dict:
    """The metrics.json of a checkpoint directory."""
    return json.loads((Path(out_dir) / ckpt.METRICS).read_text())


def shuffled_batches(n: int, batch: int, rng: np.random.Generator) -> list[np.ndarray]:
    """A shuffled partition of range(n) into batches of at most ``batch``."""
    order = rng.permutation(n)
    return [order[i : i + batch] for i in range(0, n, batch)]


def optimiser_step(optimiser: torch.optim.Optimizer, loss: torch.Tensor) -> None:
    """One gradient step on ``loss``."""
    optimiser.zero_grad()
    loss.backward()
    optimiser.step()


def _add(a: Sums, b: Sums) -> Sums:
    return {k: a.get(k, 0.0) + v for k, v in b.items()}


def mean_sums(sums: Sums, prefix: str = "train") -> dict:
    """``{prefix}_{key}``: each sum over the samples divided by their number."""
    n = max(sums.get("n", 0.0), 1)
    return {f"{prefix}_{k}": v / n for k, v in sums.items() if k != "n"}


@dc.dataclass
class Panel:
    """One plot of curves.png: history keys drawn per epoch, with their legend
    labels ("" draws no legend entry), and optional dashed reference lines
    (value, label)."""

    ylabel: str
    lines: Sequence[tuple[str, str]]
    references: Sequence[tuple[float, str]] = ()
    title: str = ""
    log: bool = False


def save_curves(
    out_dir: Path,
    history: list[dict],
    panels: Sequence[Panel],
    *,
    panel_width: float = 4.5,
    dpi: int = 100,
) -> None:
    """The history's curves per epoch as curves.png, one plot a panel (written by
    hand on matplotlib: the three tasks' figures differ only in what they plot)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    epochs = [h["epoch"] for h in history]
    fig, axes = plt.subplots(1, len(panels), figsize=(panel_width * len(panels), 3.5))
    for ax, panel in zip(np.atleast_1d(axes), panels, strict=True):
        labelled = False
        for key, label in panel.lines:
            ys = [h.get(key) for h in history]
            if any(y is not None for y in ys):
                ax.plot(epochs, ys, marker=".", label=label or None)
                labelled |= bool(label)
        for value, label in panel.references:
            ax.axhline(value, color="grey", linestyle="--", label=label)
            labelled = True
        ax.set_xlabel("epoch")
        ax.set_ylabel(panel.ylabel)
        if panel.title:
            ax.set_title(panel.title)
        if panel.log:
            ax.set_yscale("log")
            ax.grid(True, alpha=0.3)
        if labelled:
            ax.legend()
    fig.tight_layout()
    atomic_write(
        Path(out_dir) / ckpt.CURVES, lambda tmp: fig.savefig(tmp, format="png", dpi=dpi)
    )
    plt.close(fig)


@dc.dataclass
class Trainer:
    """One training run writing a checkpoint directory. ``Trainer.start`` checks
    the run before any data is read; ``restore`` loads the state a resumed run
    continues from; ``fit`` runs the remaining epochs.

    ``config`` is the run's typed config: it has ``epochs``, ``seed``,
    ``num_threads`` and ``device`` fields and round-trips through YAML.
    """

    config: object
    out_dir: Path
    resume: bool
    has_state: bool
    progress: bool

    @classmethod
    def start(
        cls,
        config,
        out_dir: Path,
        *,
        resume: bool,
        progress: bool,
        may_change: Sequence[str],
        seed_torch: bool = True,
    ) -> "Trainer":
        """Checks the run: raises ValueError for a device that is not there, a
        checkpoint in the way (check_out_dir), a config that differs from the
        resumed one in more than ``may_change``, a truncated training state; then
        sets torch's threads and (``seed_torch``) its global seed."""
        out_dir = Path(out_dir)
        check_device(config.device)
        has_state = check_out_dir(out_dir, resume=resume)
        if resume and has_state:
            stored = ckpt.load_config(out_dir, type(config))
            free = {f: getattr(config, f) for f in may_change}
            if dc.replace(stored, **free) != config:
                raise ValueError(
                    f"{out_dir}: its config.yaml differs from this run's (only "
                    f"{', '.join(may_change)} may change on resume)"
                )
            ckpt.check_training_state(out_dir)
        if config.num_threads:
            torch.set_num_threads(config.num_threads)
        if seed_torch:
            torch.manual_seed(config.seed)
        return cls(config, out_dir, resume, has_state, progress)

    @property
    def resuming(self) -> bool:
        """Whether this run continues a stored training state."""
        return self.resume and self.has_state

    def restore(self, model: torch.nn.Module, optimiser: torch.optim.Optimizer) -> dict:
        """The run's state: a resumed run's (its model and optimiser restored in
        place), else a fresh one; ``meta["normalisation"]`` is the stored one."""
        if self.resuming:
            return ckpt.load_training_state(self.out_dir, model, optimiser)
        return {"epoch": 0, "history": [], "best": None, "train_s": 0.0}

    def save_config(self) -> None:
        """Writes config.yaml, creating the directory."""
        self.out_dir.mkdir(parents=True, exist_ok=True)
        ckpt.save_config(self.out_dir, self.config)

    def fit(
        self,
        model: torch.nn.Module,
        optimiser: torch.optim.Optimizer,
        meta: dict,
        *,
        num_samples: int,
        batch_size: int,
        prepare_s: float,
        train_batch: Callable[[np.ndarray, torch.Generator], Sums],
        evaluate: Callable[[], dict],
        describe: Callable[[dict], dict],
        curves: Callable[[list[dict]], None],
        summarise: Callable[[Sums, float], dict] = lambda sums, _: mean_sums(sums),
        best_key: str = "val_loss",
        normalisation: dict | None = None,
        curves_every: int = 1,
        postfix: Callable[[Sums], dict] | None = None,
        report: Callable[[dict], str] | None = None,
    ) -> dict:
        """Trains from epoch ``meta["epoch"] + 1`` to ``config.epochs``; returns
        metrics.json's content.

        Each epoch: ``train_batch(indices, generator)`` for every batch (it steps
        the optimiser and returns metric sums), the row ``{"epoch", **summarise(sums,
        train_s), **evaluate(), "epoch_s"}``, the best weights by ``row[best_key]``
        (``train_loss`` without validation), the training state (with
        ``normalisation``), the weights, metrics.json (``describe(meta)``, then
        ``prepare_s`` (the data's preparation time), train_s, epochs, best and
        history), curves.png every ``curves_every``
        epochs and after the last. ``postfix(sums)`` labels the progress bar;
        ``report(row)`` is printed after each epoch (with the progress bar).
        """
        config, out_dir = self.config, self.out_dir
        for epoch in range(meta["epoch"] + 1, config.epochs + 1):
            t_epoch = time.perf_counter()
            generator = torch.Generator().manual_seed(config.seed * 100_003 + epoch)
            rng = np.random.default_rng([config.seed, epoch])
            bar = tqdm(
                shuffled_batches(num_samples, batch_size, rng),
                desc=f"epoch {epoch}/{config.epochs}",
                unit="batch",
                disable=not self.progress,
                leave=False,
            )
            sums: Sums = {}
            for idx in bar:
                sums = _add(sums, train_batch(idx, generator))
                if postfix is not None:
                    bar.set_postfix(**postfix(sums))
            train_s = time.perf_counter() - t_epoch
            row = {"epoch": epoch, **summarise(sums, train_s)}
            row.update(evaluate())
            row["epoch_s"] = time.perf_counter() - t_epoch
            meta["history"].append(row)
            meta["epoch"] = epoch
            meta["train_s"] += row["epoch_s"]
            key = best_key if best_key in row else "train_loss"
            if meta["best"] is None or row[key] < meta["best"]["value"]:
                meta["best"] = {"epoch": epoch, "key": key, "value": row[key]}
                ckpt.save_weights(out_dir / ckpt.BEST_WEIGHTS, model, {"epoch": epoch})
            # The checkpoint format's field ({} for a task without actions).
            meta["normalisation"] = normalisation or {}
            ckpt.save_training_state(out_dir, model, optimiser, meta)
            ckpt.save_weights(out_dir / ckpt.WEIGHTS, model, {"epoch": epoch})
            if report is not None and self.progress:
                tqdm.write(report(row))
            metrics = describe(meta) | {
                "prepare_s": prepare_s,
                "train_s": meta["train_s"],
                "epochs": epoch,
                "best": meta["best"],
                "history": meta["history"],
            }
            ckpt.save_metrics(out_dir, metrics)
            if epoch % curves_every == 0 or epoch == config.epochs:
                curves(meta["history"])
        return ckpt_metrics(out_dir)
