"""A synthetic evaluation episode (no simulation), imported by name: for testing
evaluate_skill's bookkeeping only, never for a reported figure; and a tiny, loadable
(untrained) checkpoint for evaluate_skill's checks of the policy."""

import os
from pathlib import Path

import numpy as np

from w2s_drake.evaluation.skill_evaluation import EvalItem


def synthetic_eval(item: EvalItem) -> dict:
    """The oracle succeeds unless seed % 10 == 0; the learnt skill unless seed % 4
    == 0; categories alternate between mug and bolt."""
    rng = np.random.default_rng(item.spec.seed)
    seed = item.spec.seed
    ok = seed % 10 != 0 if item.checkpoint is None else seed % 4 != 0
    return {
        "index": item.spec.index,
        "seed": seed,
        "policy": item.policy_name,
        "success": bool(ok),
        "collision": False,
        "failure_reason": "" if ok else "timeout",
        "object_source": ("mug", "bolt")[item.spec.index % 2] + "/8/0",
        "approach_band": item.spec.approach_band,
        "num_steps": int(rng.integers(10, 20)),
        "wall_s": 0.0,
    }


def flaky_eval(item: EvalItem) -> dict:
    """synthetic_eval, but raises for every index = 0 mod 3 while $W2S_TEST_FLAKY is
    set (a worker error that a rerun, once it is fixed, gets past)."""
    if os.environ.get("W2S_TEST_FLAKY") and item.spec.index % 3 == 0:
        raise RuntimeError(f"simulator crashed on episode {item.spec.index}")
    return synthetic_eval(item)


def tiny_checkpoint(path: Path, *, task: str = "grasp", seed: int = 0) -> str:
    """A loadable checkpoint of a tiny untrained network (its actions mean nothing)."""
    import dataclasses as dc

    from w2s_test_networks import TINY_POLICY

    from w2s_drake.learning.bc_dataset import ActionNormalisation
    from w2s_drake.learning.bc_training import TrainConfig, write_initial_checkpoint

    config = dc.replace(TrainConfig(network=TINY_POLICY), task=task, seed=seed)
    write_initial_checkpoint(config, Path(path), ActionNormalisation())
    return str(path)


def slow_eval(item: EvalItem) -> dict:
    """synthetic_eval after $W2S_TEST_SLEEP seconds (default 0.05)."""
    import time

    time.sleep(float(os.environ.get("W2S_TEST_SLEEP", "0.05")))
    return synthetic_eval(item)


def logged_eval(item: EvalItem) -> dict:
    """synthetic_eval that first appends "index policy pid" to the file named by
    $W2S_TEST_CALLS; while $W2S_TEST_RAISE is "index:policy:error" (or ":interrupt")
    that half raises a RuntimeError (or a KeyboardInterrupt, as a Ctrl-C would)."""
    with open(os.environ["W2S_TEST_CALLS"], "a") as f:
        f.write(f"{item.spec.index} {item.policy_name} {os.getpid()}\n")
    index, policy, kind = (os.environ.get("W2S_TEST_RAISE") or "::").split(":")
    if (str(item.spec.index), item.policy_name) == (index, policy):
        if kind == "interrupt":
            raise KeyboardInterrupt
        raise RuntimeError(f"simulator crashed on episode {index} ({policy})")
    return synthetic_eval(item)
