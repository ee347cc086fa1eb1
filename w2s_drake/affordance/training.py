"""Training the affordance model on rollout datasets (shared/paper/ §2.2): BCE on the
rollouts' labels, positives weighted by the training data's negatives / positives,
Adam at a constant 1e-4, batches of whole scenes (each scene encoded once, all its
starts scored), validation each epoch, a checkpoint directory like the skills'
(learning/checkpoint.py: config.yaml, weights, best weights by validation loss, the
training state --resume reads, metrics.json, curves.png), deterministic under a seed
on the CPU."""

import dataclasses as dc
import time
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from w2s_drake.affordance.metrics import auroc, top_start_success
from w2s_drake.affordance.network import (
    AffordanceNetwork,
    AffordanceNetworkConfig,
    affordance_preset,
    empty_obstacles,
)
from w2s_drake.datasets.rollout_dataset import RolloutDataset, SceneRollouts
from w2s_drake.fileio import atomic_write
from w2s_drake.learning import checkpoint as ckpt
from w2s_drake.learning.bc_training import check_device, check_out_dir, ckpt_metrics
from w2s_drake.learning.pointnet2 import SamplingIndices, compute_sampling, fps_indices
from w2s_drake.learning.policy_network import count_parameters

# Settings a resumed run may change (the rest must equal the checkpoint's).
RESUME_MAY_CHANGE = ("epochs", "num_threads", "data", "val_data")


@dc.dataclass
class AffordanceTrainConfig:
    """One affordance training run. Round-trips through YAML (yaml_dump_typed)."""

    task: str = "grasp"
    network: AffordanceNetworkConfig = dc.field(default_factory=AffordanceNetworkConfig)
    epochs: int = 30
    # Scenes per batch (every start of each is scored).
    batch_scenes: int = 8
    lr: float = 1e-4
    seed: int = 0
    # Share of the training scenes used (for the learning curve), from the start of
    # a seeded shuffle.
    fraction: float = 1.0
    data: list[str] = dc.field(default_factory=list)
    val_data: list[str] = dc.field(default_factory=list)
    num_threads: int = 2
    device: str = "cpu"

    def __post_init__(self):
        if self.task not in ("grasp", "place"):
            raise ValueError(f"AffordanceTrainConfig.task: {self.task!r}")
        if self.epochs < 1 or self.batch_scenes < 1:
            raise ValueError("AffordanceTrainConfig: epochs and batch_scenes >= 1")
        if not 0 < self.fraction <= 1:
            raise ValueError(f"AffordanceTrainConfig.fraction: {self.fraction}")
        if not self.lr > 0:
            raise ValueError(f"AffordanceTrainConfig.lr: {self.lr}")


def train_affordance_preset(name: str, **overrides) -> AffordanceTrainConfig:
    """The training config of a network preset (``cpu``, ``paper``) and variant."""
    variant = {
        k: overrides.pop(k)
        for k in ("graph", "conv", "edge_features")
        if k in overrides
    }
    return AffordanceTrainConfig(
        network=affordance_preset(name, **variant), **overrides
    )


@dc.dataclass
class SceneSample:
    """One scene's network inputs and labels, sampling indices computed once."""

    key: str
    env_type: int
    target: np.ndarray
    obstacles: np.ndarray
    target_sampling: SamplingIndices
    obstacle_sampling: SamplingIndices
    q: np.ndarray
    labels: np.ndarray


def scene_inputs(
    target_W: np.ndarray, obstacles_W: np.ndarray, network: AffordanceNetworkConfig
) -> tuple[np.ndarray, np.ndarray, SamplingIndices, SamplingIndices]:
    """The network's inputs for an observation: both clouds resampled to its sizes
    by FPS (an empty obstacle cloud: the stand-in) and their SA indices."""

    def fixed(points: np.ndarray, n: int) -> np.ndarray:
        points = np.asarray(points, np.float32).reshape(-1, 3)
        if len(points) == 0:
            return empty_obstacles(n)
        return points[fps_indices(points, n)].astype(np.float32)

    target = fixed(target_W, network.target_points)
    obstacles = fixed(obstacles_W, network.obstacle_points)
    return (
        target,
        obstacles,
        compute_sampling(target, network.target_sa1, network.target_sa2),
        compute_sampling(obstacles, network.obstacle_sa1, network.obstacle_sa2),
    )


def scene_sample(
    record: SceneRollouts, network: AffordanceNetworkConfig, key: str
) -> SceneSample:
    """A recorded scene's inputs (scene_inputs), start configurations and labels."""
    target, obstacles, target_sampling, obstacle_sampling = scene_inputs(
        record.target_W, record.obstacles_W, network
    )
    return SceneSample(
        key=key,
        env_type=record.env_type,
        target=target,
        obstacles=obstacles,
        target_sampling=target_sampling,
        obstacle_sampling=obstacle_sampling,
        q=np.asarray(record.q, np.float32),
        labels=np.asarray(record.success, np.float32),
    )


def read_scene_samples(
    dirs: Iterable[str], task: str, network: AffordanceNetworkConfig, progress=False
) -> list[SceneSample]:
    out = []
    for d in dirs:
        ds = RolloutDataset(Path(d).expanduser())
        if ds.task != task:
            raise ValueError(f"{d} holds {ds.task} rollouts, not {task}")
        for record in tqdm(
            ds, total=len(ds), desc=f"scenes of {d}", disable=not progress
        ):
            out.append(scene_sample(record, network, f"{d}#{record.index}"))
    return out


def collate(samples: list[SceneSample]) -> dict:
    """Tensors of a batch of scenes: clouds (S, N, 3), SamplingIndices (S, ...), and
    the B = sum K starts' q, labels and scene index."""

    def stack(field):
        return SamplingIndices(
            *(
                torch.as_tensor(
                    np.stack([getattr(getattr(s, field), f) for s in samples])
                )
                for f in SamplingIndices.FIELDS
            )
        )

    return {
        "target": torch.as_tensor(np.stack([s.target for s in samples])),
        "obstacles": torch.as_tensor(np.stack([s.obstacles for s in samples])),
        "target_sampling": stack("target_sampling"),
        "obstacle_sampling": stack("obstacle_sampling"),
        "q": torch.as_tensor(np.concatenate([s.q for s in samples])),
        "labels": torch.as_tensor(np.concatenate([s.labels for s in samples])),
        "scene": torch.as_tensor(
            np.concatenate([np.full(len(s.q), i) for i, s in enumerate(samples)])
        ),
    }


def logits_of(model: AffordanceNetwork, batch: dict) -> torch.Tensor:
    encoding = model.encode_scene(
        batch["target"],
        batch["obstacles"],
        batch["target_sampling"],
        batch["obstacle_sampling"],
    )
    return model.score(encoding, batch["q"], batch["scene"])


def predict(model, samples: list[SceneSample], batch_scenes: int = 16) -> np.ndarray:
    """Logits of every start of ``samples``, in order."""
    model.eval()
    out = []
    with torch.no_grad():
        for i in range(0, len(samples), batch_scenes):
            out.append(logits_of(model, collate(samples[i : i + batch_scenes])).numpy())
    model.train()
    return np.concatenate(out) if out else np.zeros(0)


def evaluate(model, samples: list[SceneSample], pos_weight: float) -> dict:
    """Validation loss, AUROC, accuracy at 0.5 and the top-start figures."""
    if not samples:
        return {}
    logits = predict(model, samples)
    labels = np.concatenate([s.labels for s in samples])
    scene = np.concatenate([np.full(len(s.q), i) for i, s in enumerate(samples)])
    loss = torch.nn.functional.binary_cross_entropy_with_logits(
        torch.as_tensor(logits),
        torch.as_tensor(labels),
        pos_weight=torch.tensor(pos_weight),
    )
    top = top_start_success(logits, labels, scene)
    return {
        "val_loss": float(loss),
        "val_auroc": auroc(logits, labels > 0.5),
        "val_accuracy": float(np.mean((logits > 0) == (labels > 0.5))),
        "val_top_start_success": top["top_start_success"],
        "val_mean_start_success": top["mean_start_success"],
    }


def _shuffled(n: int, seed, batch: int) -> list[np.ndarray]:
    order = np.random.default_rng(seed).permutation(n)
    return [order[i : i + batch] for i in range(0, n, batch)]


def train_affordance(
    config: AffordanceTrainConfig,
    out_dir: Path,
    *,
    resume: bool = False,
    progress: bool = True,
    samples: list[SceneSample] | None = None,
    val_samples: list[SceneSample] | None = None,
) -> dict:
    """Trains (or resumes) the affordance model; returns metrics.json's content.

    ``samples`` / ``val_samples`` replace reading ``config.data`` / ``val_data``
    (tests). Raises ValueError, before any data is read, for a checkpoint in the way,
    a config that differs from the one resumed, a device that is not there.
    """
    out_dir = Path(out_dir)
    check_device(config.device)
    has_state = check_out_dir(out_dir, resume=resume)
    if resume and has_state:
        stored = ckpt.load_config(out_dir, AffordanceTrainConfig)
        free = {f: getattr(config, f) for f in RESUME_MAY_CHANGE}
        if dc.replace(stored, **free) != config:
            raise ValueError(
                f"{out_dir}: its config.yaml differs from this run's (only "
                f"{', '.join(RESUME_MAY_CHANGE)} may change on resume)"
            )
        ckpt.check_training_state(out_dir)
    if config.num_threads:
        torch.set_num_threads(config.num_threads)
    torch.manual_seed(config.seed)

    # 1. Data: every scene once, its SA indices computed once.
    t0 = time.perf_counter()
    if samples is None:
        samples = read_scene_samples(config.data, config.task, config.network, progress)
    if val_samples is None:
        val_samples = read_scene_samples(
            config.val_data, config.task, config.network, progress
        )
    if not samples:
        raise ValueError(f"no rollouts in {config.data}")
    keep = _shuffled(len(samples), [config.seed, 0xF4], len(samples))[0]
    samples = [
        samples[i]
        for i in sorted(keep[: max(1, round(config.fraction * len(samples)))])
    ]
    labels = np.concatenate([s.labels for s in samples])
    positives = float(labels.sum())
    pos_weight = (len(labels) - positives) / max(positives, 1.0)
    prepare_s = time.perf_counter() - t0

    # 2. Model, optimiser, or the state to resume.
    model = AffordanceNetwork(config.network)
    optimiser = torch.optim.Adam(model.parameters(), lr=config.lr)
    meta = {"epoch": 0, "history": [], "best": None, "train_s": 0.0}
    if resume and has_state:
        meta = ckpt.load_training_state(out_dir, model, optimiser)
    out_dir.mkdir(parents=True, exist_ok=True)
    ckpt.save_config(out_dir, config)
    weight = torch.tensor(pos_weight)

    # 3. Epochs.
    for epoch in range(meta["epoch"] + 1, config.epochs + 1):
        t_epoch = time.perf_counter()
        total, n = 0.0, 0
        batches = _shuffled(len(samples), [config.seed, epoch], config.batch_scenes)
        bar = tqdm(
            batches,
            desc=f"epoch {epoch}/{config.epochs}",
            disable=not progress,
            leave=False,
        )
        for idx in bar:
            batch = collate([samples[i] for i in idx])
            loss = torch.nn.functional.binary_cross_entropy_with_logits(
                logits_of(model, batch), batch["labels"], pos_weight=weight
            )
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            total += float(loss.detach()) * len(batch["labels"])
            n += len(batch["labels"])
        row = {"epoch": epoch, "train_loss": total / max(n, 1)}
        row.update(evaluate(model, val_samples, pos_weight))
        row["epoch_s"] = time.perf_counter() - t_epoch
        meta["history"].append(row)
        meta["epoch"] = epoch
        meta["train_s"] += row["epoch_s"]
        key = "val_loss" if "val_loss" in row else "train_loss"
        if meta["best"] is None or row[key] < meta["best"]["value"]:
            meta["best"] = {"epoch": epoch, "key": key, "value": row[key]}
            ckpt.save_weights(out_dir / ckpt.BEST_WEIGHTS, model, {"epoch": epoch})
        meta["normalisation"] = {}  # the checkpoint format's field; no actions here
        ckpt.save_training_state(out_dir, model, optimiser, meta)
        ckpt.save_weights(out_dir / ckpt.WEIGHTS, model, {"epoch": epoch})
        metrics = {
            "task": config.task,
            "preset": config.network.preset,
            "variant": config.network.variant(),
            "parameters": count_parameters(model),
            "train_scenes": len(samples),
            "train_rollouts": len(labels),
            "train_positives": int(positives),
            "pos_weight": pos_weight,
            "val_scenes": len(val_samples),
            "val_rollouts": int(sum(len(s.labels) for s in val_samples)),
            "prepare_s": prepare_s,
            "train_s": meta["train_s"],
            "epochs": epoch,
            "best": meta["best"],
            "history": meta["history"],
        }
        ckpt.save_metrics(out_dir, metrics)
        _save_curves(out_dir, meta["history"])
    return ckpt_metrics(out_dir)


def _save_curves(out_dir: Path, history: list[dict]) -> None:
    """Loss and validation AUROC per epoch as curves.png."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    epochs = [h["epoch"] for h in history]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5))
    for key, label in (("train_loss", "train"), ("val_loss", "val")):
        if any(key in h for h in history):
            a.plot(epochs, [h.get(key) for h in history], marker=".", label=label)
    a.set_xlabel("epoch")
    a.set_ylabel("weighted BCE")
    a.legend()
    if any("val_auroc" in h for h in history):
        b.plot(epochs, [h.get("val_auroc") for h in history], marker=".")
    b.set_xlabel("epoch")
    b.set_ylabel("validation AUROC")
    fig.tight_layout()
    atomic_write(
        out_dir / ckpt.CURVES, lambda tmp: fig.savefig(tmp, format="png", dpi=100)
    )
    plt.close(fig)
