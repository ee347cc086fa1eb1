"""Synthetic rollout workers and a tiny skill for the rollout tests (no simulation in
the workers): every field is a function of the work item, for testing the dataset,
resume and the run only, never for a reported figure."""

import os
from pathlib import Path

import numpy as np

from w2s_drake.affordance.rollouts import RolloutSceneSpec, SceneFailure
from w2s_drake.datasets.rollout_dataset import SceneRollouts
from w2s_drake.learning.bc_training import train_preset, train_skill
from w2s_drake.skills.benchmarks import synthetic_approach_episode
from w2s_drake.skills.start_sampler import StartDomain


def tiny_skill(root: Path) -> Path:
    """A 1-epoch grasp checkpoint on synthetic episodes, with a start domain."""
    rng = np.random.default_rng(0)
    records = [synthetic_approach_episode(rng, steps=6, index=i) for i in range(3)]
    config = train_preset("cpu", epochs=1, val_fraction=0.0)
    train_skill(config, root, records=records, progress=False)
    StartDomain(
        task="grasp", distance_m=[0.15, 0.3], view_angle_rad=0.25, source="test"
    ).save(root / "start_domain.json")
    return root


def synthetic_scene(spec: RolloutSceneSpec) -> SceneRollouts:
    rng = np.random.default_rng(spec.seed)
    K = spec.starts + spec.away
    success = rng.random(K) < 0.4
    success[spec.starts :] = False
    reasons = [
        "" if ok else ("collision: panda_hand/box" if rng.random() < 0.5 else "dropped")
        for ok in success
    ]
    reasons[spec.starts :] = ["camera looking away (not simulated)"] * spec.away
    return SceneRollouts(
        task=spec.task,
        index=spec.index,
        seed=spec.seed,
        env_type=spec.env_type,
        split=spec.split,
        scene_yaml=f"seed: {spec.seed}\n",
        object_source=f"mug/{spec.index % 3}/0",
        target_W=rng.normal(size=(8, 3)).astype(np.float32),
        obstacles_W=rng.normal(size=(16, 3)).astype(np.float32),
        q_views=rng.normal(size=(2, 7)),
        q=rng.normal(size=(K, 7)),
        success=success,
        collision=np.array([r.startswith("collision") for r in reasons]),
        failure_reason=reasons,
        steps=np.where(np.arange(K) < spec.starts, 30, 0).astype(np.int32),
        rollout_seed=rng.integers(0, 2**31, size=K),
        looking_away=np.arange(K) >= spec.starts,
        distance_m=rng.random(K),
        view_angle_rad=rng.random(K),
        target_pixels=rng.integers(1, 500, size=K).astype(np.int32),
        sampling={"tries": K},
        timings={"generate_s": 0.0},
        settings=spec.settings(),
    )


def mixed_scene(spec: RolloutSceneSpec):
    """Every third scene has no start (an outcome); $W2S_TEST_RAISE_AT raises; an
    index of $W2S_TEST_STOP_AT stops the run as Ctrl-C would."""
    if spec.index == int(os.environ.get("W2S_TEST_STOP_AT", "-1")):
        raise KeyboardInterrupt
    if spec.index == int(os.environ.get("W2S_TEST_RAISE_AT", "-1")):
        raise RuntimeError("a bug in the worker")
    if spec.index % 3 == 2:
        return SceneFailure("NoStartError: no start (test)")
    return synthetic_scene(spec)
