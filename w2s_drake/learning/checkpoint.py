"""Skill-policy checkpoint directories: what a training run writes and a policy loads.

::

    DIR/
      config.yaml                 TrainConfig (yaml_dump_typed): task, network sizes,
                                  loss weights, optimiser, data, seed
      normalisation.json          ActionNormalisation of the training translations
      weights.safetensors         network weights after the last finished epoch
      best_weights.safetensors    network weights of the lowest validation loss
      training_state.safetensors  weights + Adam moments + (metadata) epoch, history:
                                  the one file --resume reads, written atomically,
                                  so a kill leaves the previous epoch's state
      metrics.json                per-epoch history, best epoch, data sizes, timings
      curves.png                  training / validation curves

No pickles: tensors are safetensors, everything else YAML / JSON. Every reader here
raises CheckpointError, one line naming the file, for a file that is missing,
truncated, malformed or of another network than config.yaml describes.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import torch
from pydrake.common.yaml import yaml_dump_typed
from safetensors import SafetensorError
from safetensors.torch import load_file, safe_open, save_file

from w2s_drake.fileio import (
    atomic_write,
    atomic_write_json,
    atomic_write_text,
    load_yaml_typed,
    one_line,
)

CONFIG = "config.yaml"
NORMALISATION = "normalisation.json"
WEIGHTS = "weights.safetensors"
BEST_WEIGHTS = "best_weights.safetensors"
TRAINING_STATE = "training_state.safetensors"
METRICS = "metrics.json"
CURVES = "curves.png"
# Deployment settings of the learnt policy (optional): {"logit_offset": x}, the amount
# BCSkillPolicy lowers its gripper logit by (docs/skills.md, "Gripper threshold").
GRIPPER = "gripper.json"
# Files that make a directory a checkpoint (train_skill will not write over them
# unless it resumes the run that wrote them).
CHECKPOINT_FILES = (CONFIG, NORMALISATION, WEIGHTS, BEST_WEIGHTS, TRAINING_STATE)


class CheckpointError(ValueError):
    """A checkpoint file is missing, truncated, malformed or does not fit the
    network its config.yaml describes; the message names the file and says why."""


def gripper_logit_offset(checkpoint_dir: Path) -> float:
    """The checkpoint's gripper logit offset (GRIPPER), 0 if it has none."""
    path = Path(checkpoint_dir) / GRIPPER
    if not path.is_file():
        return 0.0
    try:
        offset = float(json.loads(path.read_text())["logit_offset"])
    except (ValueError, KeyError, TypeError) as e:
        raise ValueError(f'{path}: expected {{"logit_offset": number}} ({e})') from e
    if not math.isfinite(offset):
        raise ValueError(f"{path}: logit_offset must be finite, got {offset}")
    return offset


def save_gripper_logit_offset(checkpoint_dir: Path, offset: float) -> None:
    """Writes GRIPPER (atomically); BCSkillPolicy then lowers its logit by offset."""
    if not math.isfinite(offset):
        raise ValueError(f"gripper logit offset must be finite, got {offset!r}")
    atomic_write_json(Path(checkpoint_dir) / GRIPPER, {"logit_offset": float(offset)})


def save_config(out_dir: Path, config) -> None:
    atomic_write_text(Path(out_dir) / CONFIG, yaml_dump_typed(config))


def load_config(out_dir: Path, schema):
    """The checkpoint's config as ``schema`` (a dataclass type)."""
    path = Path(out_dir) / CONFIG
    if not path.exists():
        raise CheckpointError(f"{path}: not a skill checkpoint (no {CONFIG})")
    try:
        return load_yaml_typed(schema, path=path)
    except ValueError as e:
        raise CheckpointError(str(e)) from None


def load_normalisation(out_dir: Path) -> dict:
    """The checkpoint's NORMALISATION: translation_mean, translation_std (3 finite
    values each, std > 0), and where present joint_mean, joint_std (a joint-space
    policy's: 7 finite values each, std > 0), checked."""
    path = Path(out_dir) / NORMALISATION
    if not path.is_file():
        raise CheckpointError(f"{path}: missing from the checkpoint")
    try:
        norm = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise CheckpointError(f"{path}: not valid JSON ({e})") from None
    keys = ("translation_mean", "translation_std")
    try:
        values = {k: [float(v) for v in norm[k]] for k in keys}
    except (KeyError, TypeError, ValueError):
        raise CheckpointError(
            f"{path}: need {keys[0]} and {keys[1]}, 3 numbers each"
        ) from None
    mean, std = values[keys[0]], values[keys[1]]
    if len(mean) != 3 or len(std) != 3 or not all(map(math.isfinite, mean + std)):
        raise CheckpointError(f"{path}: need 3 finite numbers each, got {values}")
    if min(std) <= 0:
        raise CheckpointError(f"{path}: translation_std must be > 0, got {std}")
    if norm.get("joint_mean") or norm.get("joint_std"):
        try:
            joints = {
                k: [float(v) for v in norm[k]] for k in ("joint_mean", "joint_std")
            }
        except (KeyError, TypeError, ValueError):
            raise CheckpointError(f"{path}: need joint_mean and joint_std") from None
        flat = joints["joint_mean"] + joints["joint_std"]
        if len(flat) != 14 or not all(map(math.isfinite, flat)):
            raise CheckpointError(f"{path}: need 7 finite joint values each")
        if min(joints["joint_std"]) <= 0:
            raise CheckpointError(f"{path}: joint_std must be > 0")
        values.update(joints)
    return values


def save_weights(path: Path, module: torch.nn.Module, metadata: dict) -> None:
    """The module's state dict as safetensors, ``metadata`` stored as JSON text."""
    tensors = {k: v.detach().cpu().contiguous() for k, v in module.state_dict().items()}
    meta = {"json": json.dumps(metadata, sort_keys=True)}
    atomic_write(path, lambda tmp: save_file(tensors, str(tmp), metadata=meta))


def load_weights(path: Path, module: torch.nn.Module) -> dict:
    """Loads weights into ``module`` (strictly); returns the stored metadata."""
    path = Path(path)
    if not path.exists():
        raise CheckpointError(f"{path}: no such weights file")
    tensors = _read_tensors(path)
    try:
        module.load_state_dict(tensors, strict=True)
    except RuntimeError as e:
        raise CheckpointError(f"{path}: {_mismatch(e)}") from None
    return _metadata(path)


def _read_tensors(path: Path) -> dict[str, torch.Tensor]:
    """Every tensor of a safetensors file (CheckpointError if it is unreadable)."""
    try:
        return load_file(str(path))
    except (SafetensorError, OSError, ValueError, RuntimeError) as e:
        raise CheckpointError(
            f"{path}: not a readable safetensors file, truncated or corrupt? "
            f"({one_line(e)})"
        ) from None


def _mismatch(e: RuntimeError) -> str:
    """load_state_dict's complaint in one line: its first problem, and how many."""
    lines = [line.strip() for line in str(e).splitlines()[1:] if line.strip()]
    first = lines[0] if lines else one_line(e)
    more = f" (and {len(lines) - 1} more)" if len(lines) > 1 else ""
    return f"the weights do not fit config.yaml's network: {first}{more}"


def _metadata(path: Path) -> dict:
    try:
        with safe_open(str(path), framework="pt") as f:
            return json.loads((f.metadata() or {}).get("json", "{}"))
    except (SafetensorError, OSError, json.JSONDecodeError) as e:
        raise CheckpointError(f"{path}: unreadable metadata ({one_line(e)})") from None


def save_training_state(
    out_dir: Path, model: torch.nn.Module, optimiser: torch.optim.Optimizer, meta: dict
) -> None:
    """Weights, Adam moments and ``meta`` (epoch, history, ...) in one atomic file."""
    tensors = {
        f"model.{k}": v.detach().cpu().contiguous()
        for k, v in model.state_dict().items()
    }
    opt = optimiser.state_dict()
    for index, state in opt["state"].items():
        for key, value in state.items():
            tensors[f"optim.{index}.{key}"] = value.detach().cpu().reshape(-1)
    meta = {**meta, "param_groups": opt["param_groups"]}
    text = {"json": json.dumps(meta, sort_keys=True)}
    path = Path(out_dir) / TRAINING_STATE
    atomic_write(path, lambda tmp: save_file(tensors, str(tmp), metadata=text))


def load_training_state(
    out_dir: Path, model: torch.nn.Module, optimiser: torch.optim.Optimizer
) -> dict:
    """Restores what save_training_state wrote; returns its ``meta``."""
    path = Path(out_dir) / TRAINING_STATE
    if not path.exists():
        raise CheckpointError(f"{path}: nothing to resume from")
    tensors = _read_tensors(path)
    meta = _metadata(path)
    try:
        return _restore(tensors, meta, model, optimiser)
    except (RuntimeError, KeyError, IndexError, ValueError) as e:
        problem = _mismatch(e) if isinstance(e, RuntimeError) else one_line(repr(e))
        raise CheckpointError(f"{path}: cannot restore it: {problem}") from None


def check_training_state(out_dir: Path) -> dict:
    """Reads TRAINING_STATE's tensors and metadata without restoring them (to fail
    before a resumed run prepares its data); returns the metadata.

    Raises:
        CheckpointError: the file is missing, truncated or lacks its metadata.
    """
    path = Path(out_dir) / TRAINING_STATE
    if not path.exists():
        raise CheckpointError(f"{path}: nothing to resume from")
    _read_tensors(path)
    meta = _metadata(path)
    missing = [k for k in ("epoch", "history", "normalisation") if k not in meta]
    if missing or "param_groups" not in meta:
        raise CheckpointError(f"{path}: its metadata lacks {missing or 'param_groups'}")
    return meta


def _restore(tensors: dict, meta: dict, model, optimiser) -> dict:
    model.load_state_dict(
        {k[6:]: v for k, v in tensors.items() if k.startswith("model.")}, strict=True
    )
    state: dict[int, dict] = {}
    for key, value in tensors.items():
        if key.startswith("optim."):
            _, index, name = key.split(".", 2)
            state.setdefault(int(index), {})[name] = (
                value.reshape(()) if name == "step" else value
            )
    params = [p for g in optimiser.param_groups for p in g["params"]]
    for index, s in state.items():
        for name in ("exp_avg", "exp_avg_sq"):
            s[name] = s[name].reshape(params[index].shape)
    optimiser.load_state_dict(
        {"state": state, "param_groups": meta.pop("param_groups")}
    )
    return meta


def save_metrics(out_dir: Path, metrics: dict) -> None:
    atomic_write_json(Path(out_dir) / METRICS, metrics)
