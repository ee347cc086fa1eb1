"""Training the affordance model on rollout datasets (shared/paper/ §2.2): BCE on the
rollouts' labels, positives weighted by the training data's negatives / positives,
Adam at a constant 1e-4, batches of whole scenes (each scene encoded once, all its
starts scored), validation each epoch. The epoch loop, the checkpoint directory
(config.yaml, weights, best weights by validation loss, the training state --resume
reads, metrics.json, curves.png) and the determinism under a seed on the CPU are the
shared trainer's (learning/trainer.py); this module gives it the batch loss, the
validation figures and the metrics."""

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
from w2s_drake.learning.pointnet2 import SamplingIndices, compute_sampling, fps_indices
from w2s_drake.learning.policy_network import count_parameters
from w2s_drake.learning.trainer import (
    Panel,
    Trainer,
    check_config,
    optimiser_step,
    save_curves,
    shuffled_batches,
)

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
        check_config(self, counts=("epochs", "batch_scenes"))
        if not 0 < self.fraction <= 1:
            raise ValueError(f"AffordanceTrainConfig.fraction: {self.fraction}")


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


def collate_scenes(samples: list) -> dict:
    """Tensors of a batch of scenes (SceneSample, or any sample with its clouds,
    SamplingIndices and starts q): clouds (S, N, 3), SamplingIndices (S, ...), the
    B = sum K starts' q (B, 7) and their scene index (B,)."""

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
        "scene": torch.as_tensor(
            np.concatenate([np.full(len(s.q), i) for i, s in enumerate(samples)])
        ),
    }


def collate(samples: list[SceneSample]) -> dict:
    """collate_scenes, and the starts' labels (B,)."""
    labels = np.concatenate([s.labels for s in samples])
    return collate_scenes(samples) | {"labels": torch.as_tensor(labels)}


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
    (tests). Raises ValueError where ``Trainer.start`` does (before any data is
    read), and for data without rollouts.
    """
    trainer = Trainer.start(
        config, out_dir, resume=resume, progress=progress, may_change=RESUME_MAY_CHANGE
    )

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
    rng = np.random.default_rng([config.seed, 0xF4])
    keep = shuffled_batches(len(samples), len(samples), rng)[0]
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
    meta = trainer.restore(model, optimiser)
    trainer.save_config()
    weight = torch.tensor(pos_weight)

    def train_batch(idx: np.ndarray, _generator) -> dict:
        batch = collate([samples[i] for i in idx])
        loss = torch.nn.functional.binary_cross_entropy_with_logits(
            logits_of(model, batch), batch["labels"], pos_weight=weight
        )
        optimiser_step(optimiser, loss)
        n = len(batch["labels"])
        return {"loss": float(loss.detach()) * n, "n": n}

    def describe(_meta: dict) -> dict:
        return {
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
        }

    # 3. Epochs.
    return trainer.fit(
        model,
        optimiser,
        meta,
        num_samples=len(samples),
        batch_size=config.batch_scenes,
        prepare_s=prepare_s,
        train_batch=train_batch,
        evaluate=lambda: evaluate(model, val_samples, pos_weight),
        describe=describe,
        curves=lambda history: save_curves(trainer.out_dir, history, CURVES),
    )


# curves.png: the loss and the validation AUROC per epoch.
CURVES = (
    Panel("weighted BCE", [("train_loss", "train"), ("val_loss", "val")]),
    Panel("validation AUROC", [("val_auroc", "")]),
)
