"""Training the generative baseline (baselines/cvae.py) on the successful starts of
rollout datasets: the negative ELBO with a KL weight, Adam, batches of whole scenes
(each scene encoded once, all its successful starts in the loss), validation each
epoch; the shared trainer (learning/trainer.py) runs the epochs and writes the
checkpoint directory (config.yaml, weights, best weights by validation negative ELBO,
the training state --resume reads, metrics.json, curves.png), deterministic under a
seed on the CPU.

Validation, per epoch, on the validation datasets' successful starts:

- ``val_nelbo``: the negative ELBO at beta = 1 (a bound on -log p(q | scene)), nats
  per start, with a fixed noise seed; the best weights are chosen by it;
- ``val_coverage_rad``: for each validation success, the joint-space distance
  (L2, rad) to the nearest of ``coverage_samples`` starts sampled for its scene,
  averaged (and its median): does the model put starts where the skill succeeds?
  ``marginal_coverage_rad`` (metrics.json) is the same figure for as many successful
  starts drawn from the *training* scenes at random, ignoring the scene: the
  reference a scene-blind generator reaches.
"""

# No ``from __future__ import annotations``: Drake's YAML reader needs real types.
import dataclasses as dc
import time
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from w2s_drake.affordance.training import collate_scenes, scene_inputs
from w2s_drake.baselines.cvae import (
    CVAEConfig,
    SAFeatures,
    StartCVAE,
    cvae_preset,
    load_sa_weights,
)
from w2s_drake.datasets.rollout_dataset import RolloutDataset, SceneRollouts
from w2s_drake.learning.pointnet2 import SamplingIndices
from w2s_drake.learning.policy_network import count_parameters
from w2s_drake.learning.trainer import (
    Panel,
    Trainer,
    check_config,
    optimiser_step,
    save_curves,
)

# Settings a resumed run may change (the rest must equal the checkpoint's).
RESUME_MAY_CHANGE = ("epochs", "num_threads", "data", "val_data")
# The fixed noise seed of the validation figures.
VAL_SEED = 0x5EED
# curves.png is drawn every this many epochs and after the last (matplotlib takes
# longer than an epoch here).
CURVES_EVERY = 10


@dc.dataclass
class CVAETrainConfig:
    """One CVAE training run. Round-trips through YAML (yaml_dump_typed)."""

    task: str = "grasp"
    network: CVAEConfig = dc.field(default_factory=CVAEConfig)
    epochs: int = 150
    # An affordance checkpoint whose SA stacks initialise the CVAE's ("": random),
    # and whether they stay frozen (then each scene's SA features are computed once
    # and only the pooling, recognition, prior and decoder train).
    sa_init: str = "models/affordance/grasp_cpu"
    freeze_sa: bool = True
    # Scenes per batch (all successful starts of each are in the loss).
    batch_scenes: int = 8
    lr: float = 1e-3
    # KL weight of the loss.
    beta: float = 1.0
    seed: int = 0
    # Use the first this many scenes (by index) of each dataset; 0: all (a dataset
    # still being recorded then gives a reproducible run).
    max_scenes: int = 0
    # Samples per validation scene of the coverage figure.
    coverage_samples: int = 32
    data: list[str] = dc.field(default_factory=list)
    val_data: list[str] = dc.field(default_factory=list)
    num_threads: int = 2
    device: str = "cpu"

    def __post_init__(self):
        check_config(self, counts=("epochs", "batch_scenes", "coverage_samples"))
        if not self.beta >= 0:
            raise ValueError(f"CVAETrainConfig.beta must be >= 0, got {self.beta}")
        if self.max_scenes < 0:
            raise ValueError(f"CVAETrainConfig.max_scenes: {self.max_scenes} < 0")


def train_cvae_preset(name: str, **overrides) -> CVAETrainConfig:
    """The training config of a network preset (``cpu``, ``paper``)."""
    return CVAETrainConfig(network=cvae_preset(name), **overrides)


@dc.dataclass
class StartSceneSample:
    """One scene's network inputs and its successful starts (K, 7) rad."""

    key: str
    env_type: int
    target: np.ndarray
    obstacles: np.ndarray
    target_sampling: SamplingIndices
    obstacle_sampling: SamplingIndices
    q: np.ndarray
    # The frozen SA stacks' output for this scene (set by the training run).
    sa: SAFeatures | None = None


def successful_starts(record: SceneRollouts) -> np.ndarray:
    """The starts of a scene from which the skill succeeded (without collision);
    the camera-away negatives never do."""
    ok = np.asarray(record.success, bool) & ~np.asarray(record.looking_away, bool)
    return np.asarray(record.q, np.float32)[ok]


def read_start_samples(
    dirs: Iterable[str],
    task: str,
    network: CVAEConfig,
    *,
    max_scenes: int = 0,
    progress: bool = False,
) -> list[StartSceneSample]:
    """The scenes of rollout datasets that have a successful start, their inputs
    computed once (the affordance model's ``scene_inputs``)."""
    out = []
    for d in dirs:
        ds = RolloutDataset(Path(d).expanduser())
        if ds.task != task:
            raise ValueError(f"{d} holds {ds.task} rollouts, not {task}")
        indices = ds.indices[:max_scenes] if max_scenes else ds.indices
        for index in tqdm(indices, desc=f"scenes of {d}", disable=not progress):
            record = ds.load(index)
            q = successful_starts(record)
            if len(q) == 0:
                continue
            target, obstacles, ts, os_ = scene_inputs(
                record.target_W, record.obstacles_W, network
            )
            out.append(
                StartSceneSample(
                    f"{d}#{index}", record.env_type, target, obstacles, ts, os_, q
                )
            )
    return out


def condition_of(
    model: StartCVAE, batch: dict, samples: list[StartSceneSample]
) -> torch.Tensor:
    """The condition of a batch's scenes: from their cached SA features where the
    SA stacks are frozen, else through the SA stacks."""
    if all(s.sa is not None for s in samples):
        return model.condition(
            SAFeatures(
                *(
                    torch.cat([getattr(s.sa, f.name) for s in samples])
                    for f in dc.fields(SAFeatures)
                )
            )
        )
    return model.encode_scene(
        batch["target"],
        batch["obstacles"],
        batch["target_sampling"],
        batch["obstacle_sampling"],
    )


@torch.no_grad()
def cache_sa(
    model: StartCVAE, samples: list[StartSceneSample], batch_scenes: int = 16
) -> None:
    """Computes each scene's SA features once (frozen SA stacks), in place."""
    for i in range(0, len(samples), batch_scenes):
        chunk = samples[i : i + batch_scenes]
        b = collate_scenes(chunk)
        sa = model.encode_sa(
            b["target"], b["obstacles"], b["target_sampling"], b["obstacle_sampling"]
        )
        for j, s in enumerate(chunk):
            s.sa = SAFeatures(
                *(getattr(sa, f.name)[j : j + 1] for f in dc.fields(SAFeatures))
            )


def nearest_distances(samples: np.ndarray, q: np.ndarray) -> np.ndarray:
    """For each start q (B, 7), the L2 distance (rad) to its nearest of samples
    (B, K, 7): (B,)."""
    return np.linalg.norm(samples - q[:, None, :], axis=-1).min(axis=1)


def marginal_coverage(
    train: list[StartSceneSample], val: list[StartSceneSample], k: int
) -> float:
    """Mean distance (rad) from each validation success to the nearest of k
    successful training starts drawn at random (fixed seed), scene ignored."""
    pool = np.concatenate([s.q for s in train])
    q = np.concatenate([s.q for s in val])
    rng = np.random.default_rng(VAL_SEED)
    picks = pool[rng.integers(len(pool), size=(len(q), k))]
    return float(nearest_distances(picks, q).mean())


@torch.no_grad()
def evaluate(
    model: StartCVAE, samples: list[StartSceneSample], k: int, batch_scenes: int = 16
) -> dict:
    """The validation figures of the module docstring (empty without samples)."""
    if not samples:
        return {}
    model.eval()
    generator = torch.Generator().manual_seed(VAL_SEED)
    total, nll, kl, nearest = [], [], [], []
    for i in range(0, len(samples), batch_scenes):
        chunk = samples[i : i + batch_scenes]
        batch = collate_scenes(chunk)
        c = condition_of(model, batch, chunk)
        loss = model.loss(c, batch["q"], batch["scene"], beta=1.0, generator=generator)
        total.append(loss.total.numpy())
        nll.append(loss.nll.numpy())
        kl.append(loss.kl.numpy())
        drawn = model.sample(
            c, batch["scene"].repeat_interleave(k), generator=generator
        ).numpy()
        nearest.append(nearest_distances(drawn.reshape(-1, k, 7), batch["q"].numpy()))
    model.train()
    nearest = np.concatenate(nearest)
    return {
        "val_nelbo": float(np.concatenate(total).mean()),
        "val_nll": float(np.concatenate(nll).mean()),
        "val_kl": float(np.concatenate(kl).mean()),
        "val_coverage_rad": float(nearest.mean()),
        "val_coverage_median_rad": float(np.median(nearest)),
    }


def train_cvae(
    config: CVAETrainConfig,
    out_dir: Path,
    *,
    resume: bool = False,
    progress: bool = True,
    samples: list[StartSceneSample] | None = None,
    val_samples: list[StartSceneSample] | None = None,
) -> dict:
    """Trains (or resumes) the CVAE; returns metrics.json's content.

    ``samples`` / ``val_samples`` replace reading ``config.data`` / ``val_data``
    (tests). Raises ValueError where ``Trainer.start`` does (before any data is
    read), and for data without successful starts.
    """
    trainer = Trainer.start(
        config, out_dir, resume=resume, progress=progress, may_change=RESUME_MAY_CHANGE
    )

    # 1. Data: the scenes with a successful start, their SA indices computed once.
    t0 = time.perf_counter()
    read = dict(max_scenes=config.max_scenes, progress=progress)
    if samples is None:
        samples = read_start_samples(config.data, config.task, config.network, **read)
    if val_samples is None:
        val_samples = read_start_samples(
            config.val_data, config.task, config.network, **read
        )
    if not samples:
        raise ValueError(f"no successful starts in {config.data}")
    starts = sum(len(s.q) for s in samples)
    reference = (
        marginal_coverage(samples, val_samples, config.coverage_samples)
        if val_samples
        else None
    )
    prepare_s = time.perf_counter() - t0

    # 2. Model, optimiser, or the state to resume.
    model = StartCVAE(config.network)
    if config.sa_init:
        load_sa_weights(model, Path(config.sa_init))
    if config.freeze_sa:
        for p in model.sa_parameters():
            p.requires_grad_(False)
    optimiser = torch.optim.Adam(
        [p for p in model.parameters() if p.requires_grad], lr=config.lr
    )
    meta = trainer.restore(model, optimiser)
    if config.freeze_sa:
        cache_sa(model, samples)
        cache_sa(model, val_samples)
    trainer.save_config()

    # 3. Epochs: the posterior noise of epoch e comes from the trainer's generator
    # of (seed, e), so a resumed run draws what the uninterrupted one would have.
    def train_batch(idx: np.ndarray, generator: torch.Generator) -> dict:
        chunk = [samples[i] for i in idx]
        batch = collate_scenes(chunk)
        loss = model.loss(
            condition_of(model, batch, chunk),
            batch["q"],
            batch["scene"],
            beta=config.beta,
            generator=generator,
        )
        optimiser_step(optimiser, loss.total.mean())
        return {
            "loss": float(loss.total.detach().sum()),
            "nll": float(loss.nll.detach().sum()),
            "kl": float(loss.kl.detach().sum()),
            "n": len(batch["q"]),
        }

    def describe(meta: dict) -> dict:
        return {
            "method": "cvae",
            "task": config.task,
            "preset": config.network.preset,
            "prior": config.network.prior,
            "sa_init": config.sa_init,
            "freeze_sa": config.freeze_sa,
            "parameters": count_parameters(model),
            "train_scenes": len(samples),
            "train_starts": starts,
            "val_scenes": len(val_samples),
            "val_starts": int(sum(len(s.q) for s in val_samples)),
            "marginal_coverage_rad": reference,
            "best_row": meta["history"][meta["best"]["epoch"] - 1],
        }

    return trainer.fit(
        model,
        optimiser,
        meta,
        num_samples=len(samples),
        batch_size=config.batch_scenes,
        prepare_s=prepare_s,
        train_batch=train_batch,
        evaluate=lambda: evaluate(model, val_samples, config.coverage_samples),
        describe=describe,
        curves=lambda history: save_curves(
            trainer.out_dir, history, _curves(reference)
        ),
        best_key="val_nelbo",
        curves_every=CURVES_EVERY,
    )


def _curves(reference: float | None) -> tuple[Panel, Panel]:
    """curves.png: the loss terms, and the validation coverage against the
    scene-blind reference."""
    return (
        Panel(
            "nats per start",
            [
                ("train_loss", "train loss (beta-weighted)"),
                ("val_nelbo", "val negative ELBO"),
                ("val_kl", "val KL"),
            ],
        ),
        Panel(
            "val success to nearest sample, rad",
            [("val_coverage_rad", "CVAE samples")],
            references=()
            if reference is None
            else [(reference, "training starts, scene-blind")],
        ),
    )
