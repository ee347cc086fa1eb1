"""Synthetic episode functions for the demo tests, imported by name in workers.

They make deterministic EpisodeRecords from the spec's seed (no simulation): for
testing the dataset layout, resume and the executor only, never for a reported
figure. Behaviour switches come from environment variables so that a subprocess
(``w2s demos --episode-fn ...``) can be told when to die.
"""

import os
import time

import numpy as np

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec, relative_actions
from w2s_drake.datasets.rollout_dataset import SceneRollouts

REASONS = ("dropped", "collision: panda_hand/table", "no grasp found")


def synthetic_episode(spec: EpisodeSpec) -> EpisodeRecord:
    """A record whose every field is a function of the spec (about 25% fail)."""
    rng = np.random.default_rng(spec.seed)
    T = int(rng.integers(3, 9))
    N = 16
    success = bool(rng.random() < 0.75)
    X_WE = np.tile(np.eye(4), (T, 1, 1))
    X_WE[:, :3, 3] = rng.normal(size=(T, 3))
    gripper = np.zeros(T, np.uint8)
    gripper[-1] = 1
    reason = "" if success else REASONS[int(rng.integers(len(REASONS)))]
    return EpisodeRecord(
        spec=spec,
        scene_yaml=f"seed: {spec.seed}\ntarget: {{name: box}}\n",
        object_source=f"mug/{spec.index % 3}/{spec.seed}",
        success=success,
        collision=reason.startswith("collision"),
        failure_reason=reason,
        target_cloud_E=rng.normal(size=(T, N, 3)).astype(np.float32),
        target_raw_count=rng.integers(0, 500, size=T).astype(np.int32),
        X_WE=X_WE,
        actions=relative_actions(X_WE),
        gripper=gripper,
        q=rng.normal(size=(T, 7)),
        timings={"build": 0.1, "rollout": float(rng.random())},
    )


def _stop_at() -> int:
    return int(os.environ.get("W2S_TEST_STOP_AT", "-1"))


def interrupting_episode(spec: EpisodeSpec) -> EpisodeRecord:
    """Raises KeyboardInterrupt at index $W2S_TEST_STOP_AT (an orderly Ctrl-C)."""
    if spec.index == _stop_at():
        raise KeyboardInterrupt
    return synthetic_episode(spec)


def dying_episode(spec: EpisodeSpec) -> EpisodeRecord:
    """Ends the whole process at index $W2S_TEST_STOP_AT, as kill -9 would."""
    if spec.index == _stop_at():
        os._exit(9)
    return synthetic_episode(spec)


def raising_episode(spec: EpisodeSpec) -> EpisodeRecord:
    """Raises for every index = 1 mod 4; synthetic otherwise."""
    if spec.index % 4 == 1:
        raise RuntimeError(f"oracle crashed on episode {spec.index}")
    return synthetic_episode(spec)


def slow_episode(spec: EpisodeSpec) -> EpisodeRecord:
    """Sleeps $W2S_TEST_SLEEP seconds (default 0.05) first."""
    time.sleep(float(os.environ.get("W2S_TEST_SLEEP", "0.05")))
    return synthetic_episode(spec)


def cpu_bound_episode(spec: EpisodeSpec) -> EpisodeRecord:
    """Does a fixed amount of single-threaded work ($W2S_TEST_CPU_ITERS loop steps,
    default 3e6, about 0.3 s on one free core) first.

    For measuring executor scaling before the real oracle exists (the figure is
    synthetic and reported as such).
    """
    x = 0.0
    for k in range(int(os.environ.get("W2S_TEST_CPU_ITERS", "3000000"))):
        x += (k % 7) * 0.5
    return synthetic_episode(spec)


def synthetic_scene_rollouts(
    index: int, K: int = 4, task: str = "grasp"
) -> SceneRollouts:
    """A rollout dataset's scene record (at most 4 starts), a function of its index."""
    rng = np.random.default_rng(index)
    success = np.array([True, False, False, False][:K])
    return SceneRollouts(
        task=task,
        index=index,
        seed=100 + index,
        env_type=1 + index % 6,
        split="train",
        scene_yaml=f"seed: {index}\n",
        object_source="mug/0/0",
        target_W=rng.normal(size=(8, 3)).astype(np.float32),
        obstacles_W=np.zeros((0, 3), np.float32),
        q_views=rng.normal(size=(1, 7)),
        q=rng.normal(size=(K, 7)),
        success=success,
        collision=np.array([False, True, False, False][:K]),
        failure_reason=["", "collision: panda_hand/box", "dropped", "away"][:K],
        steps=np.array([30, 12, 40, 0][:K], np.int32),
        rollout_seed=np.arange(K),
        looking_away=np.array([False, False, False, True][:K]),
        distance_m=rng.random(K),
        view_angle_rad=rng.random(K),
        target_pixels=np.arange(K, dtype=np.int32),
        sampling={"tries": 9},
        timings={"rollouts_s": 1.5},
        settings={"starts": 3},
    )
