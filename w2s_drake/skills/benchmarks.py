"""Skill-policy benchmarks: policy step latency and training throughput, one thread.

The policy step is BCSkillPolicy.act on a 512-point target cloud (the station's size):
FPS to the network's N, sampling indices, the network and the action, as in the
diagram. The networks are untrained (latency does not depend on the weights). Training
throughput is real training steps (forward, loss, backward, Adam) on synthetic
episodes, counted in demo steps per second.
"""

import tempfile
import time
from pathlib import Path

import numpy as np
import torch
from pydrake.math import RigidTransform

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec, relative_actions
from w2s_drake.learning.bc_dataset import ActionNormalisation, Batch, build_samples
from w2s_drake.learning.bc_training import (
    make_model,
    run_batch,
    train_preset,
    write_initial_checkpoint,
)
from w2s_drake.skills.bc_policy import BCSkillPolicy
from w2s_drake.skills.skill_execution import Observation


def synthetic_approach_episode(
    rng: np.random.Generator, *, steps: int = 40, points: int = 512, index: int = 0
) -> EpisodeRecord:
    """A gripper approaching a box-shaped cloud and closing at the end.

    A 6 cm box about 30 cm ahead (E's axes are the world's), off to the side by up to
    5 cm; each step moves a tenth of the way to its centre, so the action is a
    function of the cloud. Plausible shapes and magnitudes, no physics: for benchmarks
    and tests only, never for a reported quality figure.
    """
    centre_W = np.array([*rng.uniform(-0.05, 0.05, 2), 0.3])
    X_WE = np.tile(np.eye(4), (steps, 1, 1))
    for t in range(1, steps):
        X_WE[t, :3, 3] = X_WE[t - 1, :3, 3] + 0.1 * (centre_W - X_WE[t - 1, :3, 3])
    box_W = rng.uniform(-0.03, 0.03, (points, 3)) + centre_W
    clouds = np.stack([box_W - X[:3, 3] for X in X_WE]).astype(np.float32)
    clouds += rng.normal(0, 0.001, clouds.shape).astype(np.float32)
    gripper = np.zeros(steps, np.uint8)
    gripper[-1] = 1
    raw = np.full(steps, points, np.int32)
    raw[0] = 0  # one step where the camera saw nothing
    clouds[0] = 0.0
    return EpisodeRecord(
        spec=EpisodeSpec(task="grasp", index=index, seed=index),
        scene_yaml="",
        object_source=f"box/{index % 3}/{index}",
        success=True,
        collision=False,
        failure_reason="",
        target_cloud_E=clouds,
        target_raw_count=raw,
        X_WE=X_WE,
        actions=relative_actions(X_WE),
        gripper=gripper,
        q=np.zeros((steps, 7)),
    )


def _policy_step_ms(preset: str, reps: int, root: Path) -> tuple[float, float]:
    """Median wall-clock and this thread's CPU time per policy step, ms."""
    config = train_preset(preset)
    write_initial_checkpoint(config, root / preset, ActionNormalisation())
    policy = BCSkillPolicy(root / preset)
    rng = np.random.default_rng(0)
    record = synthetic_approach_episode(rng, steps=2)
    obs = Observation(record.target_cloud_E[1], 512, RigidTransform(), 1)
    memory = policy.initial_memory()
    for _ in range(5):
        policy.act(obs, memory)
    wall, cpu = [], []
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.thread_time()
        _, _, memory = policy.act(obs, memory)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
    return 1e3 * float(np.median(wall)), 1e3 * float(np.median(cpu))


def _train_samples_per_s(preset: str, batches: int, steps: int) -> float:
    config = train_preset(preset)
    rng = np.random.default_rng(0)
    records = [
        synthetic_approach_episode(rng, steps=steps, index=i)
        for i in range(config.batch_episodes)
    ]
    samples = build_samples(records, config.network)
    norm = ActionNormalisation.from_records(records)
    model = make_model(config)
    optimiser = torch.optim.Adam(model.parameters(), lr=config.lr)
    batch = Batch.collate(samples)
    run_batch(model, batch, config, norm, optimiser)  # warm-up
    t0 = time.perf_counter()
    steps = 0.0
    for _ in range(batches):
        steps += run_batch(model, batch, config, norm, optimiser)["n"]
    return steps / (time.perf_counter() - t0)


def run(quick: bool) -> dict:
    """bc_policy_step_{cpu,paper}_ms (median wall clock, one thread), the same as
    the thread's CPU time (``..._thread_ms``: what the step costs when other processes
    share the core), and bc_train_samples_per_s (cpu preset, one thread; plus the
    paper preset's unless quick)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        reps = 30 if quick else 200
        with tempfile.TemporaryDirectory(prefix="w2s_bench_bc_") as tmp:
            root = Path(tmp)
            figures = {}
            for preset in ("cpu", "paper"):
                wall, cpu = _policy_step_ms(preset, reps, root)
                figures[f"bc_policy_step_{preset}_ms"] = round(wall, 3)
                figures[f"bc_policy_step_{preset}_thread_ms"] = round(cpu, 3)
        figures["bc_train_samples_per_s"] = round(
            _train_samples_per_s("cpu", 1 if quick else 3, steps=40), 1
        )
        if not quick:
            figures["bc_train_samples_per_s_paper"] = round(
                _train_samples_per_s("paper", 1, steps=16), 1
            )
    finally:
        torch.set_num_threads(threads)
    return figures
