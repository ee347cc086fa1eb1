"""Behaviour-cloning training of a skill policy (paper supplementary §1.2).

``train_skill(config, out_dir)`` reads the demo datasets, prepares FPS / grouping per
step (bc_dataset.py; once per demo shard: sample_cache.py keeps them on disk), trains
with Adam at a constant learning rate on truncated-BPTT chunks, validates on held-out
objects after every epoch and writes the checkpoint directory (checkpoint.py) after
every epoch; ``resume=True`` continues from it. The
epoch loop and the checkpointing are the shared trainer's (trainer.py); this module
gives it the chunked batch step, the validation and the metrics.

Determinism: on CPU, the same config (seed included) gives bit-identical weights, and
a run resumed at an epoch boundary gives the same weights as one that never stopped:
the initial weights come from the seed, and each epoch's episode order from
(seed, epoch), never from a global generator's history.

A network with ``action: joint`` (BC2-joint) is trained on the demos' joint deltas
with bc_loss.joint_bc_loss; its metrics are ``*_joint_mrad`` (the mean absolute
joint-delta error, mrad) in place of the pose, translation and rotation errors.
"""

import dataclasses as dc
import time
from pathlib import Path

import numpy as np
import torch

from w2s_drake.datasets.episode import EpisodeRecord
from w2s_drake.learning import checkpoint as ckpt
from w2s_drake.learning.bc_dataset import (
    ActionNormalisation,
    Batch,
    EpisodeSamples,
    build_samples,
    split_by_object,
)
from w2s_drake.learning.bc_loss import (
    BCLossConfig,
    bc_loss,
    joint_bc_loss,
    point_matching_loss,
)
from w2s_drake.learning.policy_network import (
    PRESET_NAMES,
    PolicyNetwork,
    PolicyNetworkConfig,
    count_parameters,
    policy_preset,
)
from w2s_drake.learning.rotation import transform_from_translation_6d
from w2s_drake.learning.sample_cache import (
    SampleCache,
    dataset_samples,
    default_cache_dir,
)
from w2s_drake.learning.trainer import Panel, Trainer, check_config, save_curves

# What a trained policy is for (TrainConfig.role).
ROLES = ("skill", "bc2", "e2e")


@dc.dataclass
class TrainConfig:
    """One skill-training run. Round-trips through YAML (config.yaml)."""

    task: str = "grasp"
    # What the policy is: "skill", "bc2" (the BC2 baselines' reach to a start
    # of the ``task`` skill; its gripper logit is the hand-over), or "e2e" (the
    # end-to-end baselines' policy of the whole ``task`` episode in clutter).
    role: str = "skill"
    network: PolicyNetworkConfig = dc.field(default_factory=PolicyNetworkConfig)
    loss: BCLossConfig = dc.field(default_factory=BCLossConfig)
    # Passes over the training episodes.
    epochs: int = 100
    # Episodes per batch (each batch is cut into chunks of chunk_len steps; one Adam
    # step per chunk).
    batch_episodes: int = 8
    # Truncated-BPTT length, steps.
    chunk_len: int = 8
    # Adam's learning rate, constant.
    lr: float = 1e-4
    seed: int = 0
    # Share of the objects held out for validation when val_data is empty.
    val_fraction: float = 0.1
    # Demo dataset directories to train on, and to validate on (if given).
    data: list[str] = dc.field(default_factory=list)
    val_data: list[str] = dc.field(default_factory=list)
    # torch threads (0: leave torch's setting).
    num_threads: int = 0
    # torch device to train on ("cpu", "cuda", "cuda:1"); bit-for-bit determinism is
    # promised on the CPU only.
    device: str = "cpu"

    def __post_init__(self):
        check_config(self, counts=("epochs", "batch_episodes", "chunk_len"))
        if self.role not in ROLES:
            raise ValueError(f"TrainConfig.role {self.role!r} not in {ROLES}")
        if self.role == "skill" and self.network.action != "ee":
            raise ValueError("TrainConfig: a skill acts in end-effector space (ee)")


# TrainConfig fields a resumed run may change.
RESUME_MAY_CHANGE = ("epochs", "num_threads", "device")


def train_preset(name: str, **overrides) -> TrainConfig:
    """The training config of a preset; ``overrides`` replace its fields.

    ``cpu``: the cpu network, 8 episodes x 8-step chunks, 12 epochs (about 53 min
    on 1000 grasp demos with 2 threads on the 2-core machine: 4.4 min an epoch, plus
    5 min of sampling, which later runs and resumes read from the sample cache).
    ``paper``: the paper's network, 16 episodes x 16-step chunks, 100 epochs.
    """
    if name not in PRESET_NAMES:
        raise ValueError(f"unknown preset {name!r}; known: {PRESET_NAMES}")
    batch, chunk, epochs = {"cpu": (8, 8, 12), "paper": (16, 16, 100)}[name]
    base = TrainConfig(
        network=policy_preset(name),
        batch_episodes=batch,
        chunk_len=chunk,
        epochs=epochs,
    )
    return dc.replace(base, **overrides)


def _given(records: list[EpisodeRecord], task: str):
    tasks = {r.spec.task for r in records}
    if tasks - {task}:
        raise ValueError(f"demos are of tasks {sorted(tasks)}, training {task!r}")
    return iter(records), len(records)


def make_model(config: TrainConfig) -> PolicyNetwork:
    """The network with its initial weights, drawn from ``config.seed`` only."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(config.seed)
        return PolicyNetwork(config.network).to(config.device)


def write_initial_checkpoint(
    config: TrainConfig, out_dir: Path, norm: ActionNormalisation
) -> None:
    """A loadable checkpoint of the untrained network (benchmarks and tests: its
    actions mean nothing)."""
    out_dir = Path(out_dir)
    model = make_model(config)
    ckpt.save_config(out_dir, config)
    ckpt.atomic_write_json(out_dir / ckpt.NORMALISATION, dc.asdict(norm))
    for name in (ckpt.WEIGHTS, ckpt.BEST_WEIGHTS):
        ckpt.save_weights(out_dir / name, model, {"epoch": 0})


def predicted_transforms(out: dict, norm: ActionNormalisation) -> torch.Tensor:
    """The network outputs as relative transforms in metres: (..., 4, 4)."""
    return transform_from_translation_6d(
        norm.denormalise(out["translation"]), out["rotation_6d"]
    )


def run_batch(
    model: PolicyNetwork,
    batch: Batch,
    config: TrainConfig,
    norm: ActionNormalisation,
    optimiser: torch.optim.Optimizer | None = None,
) -> dict:
    """Runs one batch chunk by chunk, carrying the LSTM state (one Adam step per
    chunk if ``optimiser``); returns metric sums over the real steps (``n``)."""
    joint = config.network.action == "joint"
    keys = ("loss", "joint", "bce") if joint else ("loss", "pose", "bce")
    sums = dict.fromkeys((*keys, "n") if joint else (*keys, "trans", "rot", "n"), 0.0)
    state = None
    for chunk in batch.chunks(config.chunk_len):
        out, state = model(
            chunk.points, chunk.empty, chunk.sampling, state, valid=chunk.mask
        )
        if joint:
            losses = joint_bc_loss(
                norm.denormalise_joints(out["joint_delta"]),
                out["gripper_logit"],
                chunk.joint_actions,
                chunk.gripper,
                chunk.mask,
                config.loss,
            )
        else:
            X_pred = predicted_transforms(out, norm)
            losses = bc_loss(
                X_pred,
                out["gripper_logit"],
                chunk.actions,
                chunk.gripper,
                chunk.mask,
                config.loss,
            )
        if optimiser is not None:
            optimiser.zero_grad(set_to_none=True)
            losses["loss"].backward()
            optimiser.step()
            state = (state[0].detach(), state[1].detach())
        with torch.no_grad():
            n = float(chunk.mask.sum())
            m = chunk.mask
            for key in keys:
                sums[key] += float(losses[key]) * n
            sums["n"] += n
            if joint:
                continue
            trans = (X_pred[..., :3, 3] - chunk.actions[..., :3, 3]).norm(dim=-1)
            R_err = X_pred[..., :3, :3].transpose(-1, -2) @ chunk.actions[..., :3, :3]
            sums["trans"] += float(trans[m].sum())
            sums["rot"] += float(_angle_deg(R_err)[m].sum())
    return sums


def _angle_deg(R: torch.Tensor) -> torch.Tensor:
    """Rotation angles of (..., 3, 3) rotation matrices, degrees."""
    cos = ((R.diagonal(dim1=-2, dim2=-1).sum(-1) - 1) / 2).clamp(-1, 1)
    return torch.rad2deg(torch.acos(cos))


def _summarise(sums: dict, prefix: str) -> dict:
    n = max(sums["n"], 1.0)
    if "joint" in sums:
        return {
            f"{prefix}_loss": sums["loss"] / n,
            f"{prefix}_joint_mrad": 1e3 * sums["joint"] / n,
            f"{prefix}_bce": sums["bce"] / n,
        }
    return {
        f"{prefix}_loss": sums["loss"] / n,
        f"{prefix}_pose_mm": 1e3 * sums["pose"] / n,
        f"{prefix}_bce": sums["bce"] / n,
        f"{prefix}_translation_mm": 1e3 * sums["trans"] / n,
        f"{prefix}_rotation_deg": sums["rot"] / n,
    }


def _add(a: dict, b: dict) -> dict:
    return {k: a.get(k, 0.0) + v for k, v in b.items()}


def evaluate(model, samples: list[EpisodeSamples], config: TrainConfig, norm) -> dict:
    """Validation metrics (val_loss, val_pose_mm, ...) over whole episodes."""
    model.eval()
    sums: dict = {}
    with torch.no_grad():
        for start in range(0, len(samples), config.batch_episodes):
            batch = Batch.collate(samples[start : start + config.batch_episodes])
            batch = batch.to(config.device)
            sums = _add(sums, run_batch(model, batch, config, norm))
    model.train()
    return _summarise(sums, "val") if sums else {}


def constant_baseline(samples: list[EpisodeSamples], norm) -> dict:
    """The validation errors of a policy that ignores its input: it always moves by
    the mean training translation without turning (val_pose_mm, val_translation_mm,
    val_rotation_deg). A trained network should beat these by a wide margin; how much
    it does says how much it learnt from the point clouds."""
    if not samples:
        return {}
    if norm.joint_mean:
        dq = torch.as_tensor(np.concatenate([s.joint_actions for s in samples]))
        mean = torch.tensor(norm.joint_mean, dtype=dq.dtype)
        return {"val_joint_mrad": 1e3 * float((dq - mean).abs().mean())}
    actions = torch.as_tensor(np.concatenate([s.actions for s in samples]))
    constant = torch.eye(4, dtype=actions.dtype).expand_as(actions).clone()
    constant[:, :3, 3] = torch.tensor(norm.translation_mean, dtype=actions.dtype)
    return {
        "val_pose_mm": 1e3 * float(point_matching_loss(constant, actions).mean()),
        "val_translation_mm": 1e3
        * float((actions[:, :3, 3] - constant[:, :3, 3]).norm(dim=-1).mean()),
        "val_rotation_deg": float(_angle_deg(actions[:, :3, :3]).mean()),
    }


def train_skill(
    config: TrainConfig,
    out_dir: Path,
    *,
    resume: bool = False,
    progress: bool = True,
    records: list[EpisodeRecord] | None = None,
    val_records: list[EpisodeRecord] | None = None,
    sample_cache: str | None = "",
    prepare_workers: int = 1,
) -> dict:
    """Trains (or resumes training of) a skill policy; returns the final metrics.

    Args:
        config: the run; ``config.data`` / ``val_data`` name the demo datasets unless
            ``records`` / ``val_records`` are given (tests).
        out_dir: the checkpoint directory (bc_checkpoint.py).
        resume: continue from ``out_dir``'s training state (start afresh if the
            directory holds no checkpoint at all); the stored config must match
            ``config`` except for RESUME_MAY_CHANGE. A finished run resumed with
            more ``epochs`` goes on.
        sample_cache: the directory of the prepared samples of ``config.data`` and
            ``val_data`` (sample_cache.py); "" its default, None no cache.
            Samples of ``records`` are never cached.
        prepare_workers: processes preparing the samples the cache lacks (the
            samples do not depend on it).

    Raises:
        ValueError: no demos, a task mismatch, a checkpoint in the way (one this
            run did not start: weights without the training state to resume, or
            any checkpoint without ``resume``), a config that differs from the
            checkpoint's, a device that is not there, ``out_dir`` a file,
            ``prepare_workers`` < 1. CheckpointError (a ValueError): the training
            state to resume is truncated or unreadable. All are raised before data
            preparation, with nothing written.
    """
    if prepare_workers < 1:
        raise ValueError(f"prepare_workers must be >= 1, got {prepare_workers}")
    trainer = Trainer.start(
        config,
        out_dir,
        resume=resume,
        progress=progress,
        may_change=RESUME_MAY_CHANGE,
        seed_torch=False,  # make_model seeds the initial weights
    )
    out_dir = trainer.out_dir

    # 1. Data: demos -> cached samples; validation held out by object.
    t0 = time.perf_counter()
    cache = None
    if sample_cache is not None:
        cache = SampleCache(Path(sample_cache) if sample_cache else default_cache_dir())

    def prepare(given: list[EpisodeRecord] | None, dirs: list[str]):
        if given is not None:
            source, total = _given(given, config.task)
            return build_samples(source, config.network, progress=progress, total=total)
        return dataset_samples(
            dirs,
            config.task,
            config.network,
            cache=cache,
            workers=prepare_workers,
            progress=progress,
        )

    samples = prepare(records, config.data)
    if not samples:
        raise ValueError(f"no demos in {config.data}")
    if val_records is not None or config.val_data:
        train_samples = samples
        val_samples = prepare(val_records, config.val_data)
    else:
        rng = np.random.default_rng([config.seed, 0xBC])
        train_idx, val_idx = split_by_object(samples, config.val_fraction, rng)
        train_samples = [samples[i] for i in train_idx]
        val_samples = [samples[i] for i in val_idx]
    norm = ActionNormalisation.from_records(
        train_samples, joint=config.network.action == "joint"
    )
    prepare_s = time.perf_counter() - t0

    # 2. Model and optimiser, or the state to resume.
    model = make_model(config)
    optimiser = torch.optim.Adam(model.parameters(), lr=config.lr)
    meta = trainer.restore(model, optimiser)
    if trainer.resuming:
        norm = ActionNormalisation(**meta["normalisation"])
    trainer.save_config()
    ckpt.atomic_write_json(out_dir / ckpt.NORMALISATION, dc.asdict(norm))

    # 3. Epochs: train on shuffled episode batches, validate, checkpoint.
    steps_per_epoch = sum(s.num_steps for s in train_samples)
    baseline = constant_baseline(val_samples, norm)
    error = "joint" if config.network.action == "joint" else "pose"

    def train_batch(idx: np.ndarray, _generator) -> dict:
        batch = Batch.collate([train_samples[i] for i in idx]).to(config.device)
        return run_batch(model, batch, config, norm, optimiser)

    def summarise(sums: dict, train_s: float) -> dict:
        return _summarise(sums, "train") | {
            "train_samples_per_s": steps_per_epoch / max(train_s, 1e-9)
        }

    def describe(_meta: dict) -> dict:
        return {
            "task": config.task,
            "preset": config.network.preset,
            "parameters": count_parameters(model),
            "train_episodes": len(train_samples),
            "train_steps": steps_per_epoch,
            "val_episodes": len(val_samples),
            "val_objects": sorted({s.object_key for s in val_samples}),
            "val_constant_baseline": baseline,
        }

    return trainer.fit(
        model,
        optimiser,
        meta,
        num_samples=len(train_samples),
        batch_size=config.batch_episodes,
        prepare_s=prepare_s,
        train_batch=train_batch,
        evaluate=lambda: evaluate(model, val_samples, config, norm),
        describe=describe,
        curves=lambda history: save_curves(
            out_dir,
            history,
            _curves(baseline, joint=config.network.action == "joint"),
            panel_width=4,
            dpi=90,
        ),
        summarise=summarise,
        normalisation=dc.asdict(norm),
        postfix=lambda sums: {error: f"{1e3 * sums[error] / max(sums['n'], 1):.2f}"},
        report=_epoch_line,
    )


def _curves(baseline: dict, *, joint: bool = False) -> list[Panel]:
    """curves.png: loss and pose-error (a joint-space policy: joint-delta error)
    curves per epoch (training and validation), with the validation error of an
    input-blind constant policy (``baseline``) dashed."""
    panels = (
        (
            ("loss", "loss (alpha joints + beta BCE)"),
            ("joint_mrad", "joint-delta error, mrad"),
            ("bce", "hand-over BCE"),
        )
        if joint
        else (
            ("loss", "loss (alpha pose + beta BCE)"),
            ("pose_mm", "point-matching error, mm"),
            ("bce", "gripper BCE"),
        )
    )
    return [
        Panel(
            "",
            [("train_" + key, "train"), ("val_" + key, "val")],
            references=[(baseline[f"val_{key}"], "constant")]
            if f"val_{key}" in baseline
            else [],
            title=title,
            log=True,
        )
        for key, title in panels
    ]


def _epoch_line(row: dict) -> str:
    if "train_joint_mrad" in row:
        parts = [
            f"epoch {row['epoch']}",
            f"train joints {row['train_joint_mrad']:.2f} mrad",
        ]
        if "val_joint_mrad" in row:
            parts.append(
                f"val joints {row['val_joint_mrad']:.2f} mrad "
                f"(bce {row['val_bce']:.3f})"
            )
        parts.append(f"{row['train_samples_per_s']:.0f} samples/s")
        return ", ".join(parts)
    parts = [f"epoch {row['epoch']}", f"train pose {row['train_pose_mm']:.2f} mm"]
    if "val_pose_mm" in row:
        parts.append(
            f"val pose {row['val_pose_mm']:.2f} mm "
            f"(t {row['val_translation_mm']:.2f} mm, "
            f"R {row['val_rotation_deg']:.2f} deg, bce {row['val_bce']:.3f})"
        )
    parts.append(f"{row['train_samples_per_s']:.0f} samples/s")
    return ", ".join(parts)
