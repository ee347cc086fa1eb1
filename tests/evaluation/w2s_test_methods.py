"""Synthetic method-evaluation episodes (no simulation), imported by name: for
testing the evaluation's bookkeeping only, never for a reported figure; and a tiny
untrained affordance checkpoint (its scores mean nothing)."""

import os
import time
from pathlib import Path

from w2s_drake.evaluation.method_episode import EvaluationItem
from w2s_drake.evaluation.method_summary import outcome_of

STAGES = ("choose", "reach", "skill")


def synthetic_episode(item: EvaluationItem) -> dict:
    """An outcome fixed by the scene seed and the method: no scene where the scene
    seed is 0 mod 11 (for every method); otherwise naive succeeds where it is even
    and the affordance methods where it is not 0 mod 5; failures cycle through the
    stages. Writes a stand-in video where the item asks for one."""
    s = item.scene_seed
    row = item.identity()
    if s % 11 == 0:
        row.update(success=False, collision=False, stage="scene")
        row["failure_reason"] = "no scene: synthetic"
    else:
        ok = s % 2 == 0 if item.method == "naive" else s % 5 != 0
        stage = "" if ok else STAGES[s % 3]
        row.update(success=ok, collision=not ok and s % 4 == 1 and stage != "choose")
        row.update(stage=stage, failure_reason="" if ok else f"synthetic {stage}")
    row.update(scene_sha256=f"scene-{s}", target="box", result=None, wall_s=0.0)
    row["outcome"] = outcome_of(row)
    if item.video:
        Path(item.video).write_bytes(b"not really an mp4")
    return row


def slow_episode(item: EvaluationItem) -> dict:
    """synthetic_episode after $W2S_TEST_SLEEP seconds (default 0.05)."""
    time.sleep(float(os.environ.get("W2S_TEST_SLEEP", "0.05")))
    return synthetic_episode(item)


def flaky_episode(item: EvaluationItem) -> dict:
    """synthetic_episode, but raises for episode 0 while $W2S_TEST_FLAKY is set."""
    if os.environ.get("W2S_TEST_FLAKY") and item.episode == 0:
        raise RuntimeError(f"simulator crashed on {item.key}")
    return synthetic_episode(item)


def tiny_affordance_checkpoint(path: Path, task: str = "grasp") -> str:
    """A loadable ``task`` affordance checkpoint of a tiny untrained network."""
    import torch
    from w2s_test_affordance import SMALL

    from w2s_drake.affordance.network import AffordanceNetwork
    from w2s_drake.affordance.training import AffordanceTrainConfig
    from w2s_drake.learning import checkpoint as ckpt

    torch.manual_seed(0)
    network = AffordanceNetwork(SMALL)
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    ckpt.save_config(path, AffordanceTrainConfig(network=SMALL, task=task))
    ckpt.save_weights(path / ckpt.BEST_WEIGHTS, network, {})
    return str(path)
