"""A synthetic evaluation episode (no simulation), imported by name: for testing
evaluate_skill's bookkeeping only, never for a reported figure."""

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
        "num_steps": int(rng.integers(10, 20)),
        "wall_s": 0.0,
    }
