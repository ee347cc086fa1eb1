"""Replays training demos' episodes with a learnt skill and compares it with the demo.

For each demo index, the learnt policy runs in the very same episode (scene, start,
sensor noise) and one JSON line per episode says: success, steps (learnt and demo),
where the learnt TCP was when it acted with the gripper relative to where the demo's
was (distance, height difference, rotation), the step at which the learnt path first
left the demo's by more than 5 mm, and the gripper logits of its last steps. With
``--logit-offset`` the policy's logit is lowered by that much before the threshold.
With ``--teacher-forcing`` nothing is simulated: the policy is fed the demo's own
observations and each line says how far its translations are from the demo's (mean,
and over the steps where the demo moves mostly sideways / mostly forward, i.e. along
the approach axis z_E) and at which step its gripper logit first crosses 0.

    python scripts/tools/replay_against_demo.py \
        --checkpoint ~/w2s_data/skills/grasp_cpu_v2 \
        --data ~/w2s_data/grasp_train_v2 --indices 1,3,9,17,21,22,23
"""

import argparse
import json
from pathlib import Path

import h5py
import numpy as np

from w2s_drake.datasets.demo_dataset import read_manifest
from w2s_drake.datasets.demo_run import episode_seed
from w2s_drake.datasets.episode import EpisodeSpec
from w2s_drake.oracles.oracle_episode import run_oracle_episode
from w2s_drake.skills.bc_policy import BCSkillPolicy


class LoggedPolicy:
    """The learnt policy, its logits logged and lowered by ``offset``."""

    def __init__(self, policy: BCSkillPolicy, offset: float):
        self._policy, self._offset, self.logits = policy, offset, []

    def initial_memory(self):
        self.logits = []
        return self._policy.initial_memory()

    def act(self, obs, memory):
        a, logit, memory = self._policy.act(obs, memory)
        self.logits.append(float(logit))
        return a, logit - self._offset, memory


def compare(X_demo: np.ndarray, X_learnt: np.ndarray) -> dict:
    """Where the learnt path (T, 4, 4) ended and left the demo's."""
    p_demo, p_learnt = X_demo[:, :3, 3], X_learnt[:, :3, 3]
    gap = np.array([np.linalg.norm(p_demo - p, axis=1).min() for p in p_learnt])
    R = X_demo[-1, :3, :3].T @ X_learnt[-1, :3, :3]
    angle = np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))
    left = np.flatnonzero(gap > 0.005)
    return {
        "final_distance_mm": 1e3 * float(np.linalg.norm(p_learnt[-1] - p_demo[-1])),
        "final_dz_mm": 1e3 * float(p_learnt[-1, 2] - p_demo[-1, 2]),
        "final_rotation_deg": float(angle),
        "left_demo_at_step": int(left[0]) if len(left) else -1,
    }


def teacher_forced(policy: BCSkillPolicy, demo) -> dict:
    """The policy on a demo's observations (an h5py group) against its actions."""
    from pydrake.math import RigidTransform

    from w2s_drake.skills.skill_execution import Observation

    clouds, raw = demo["obs/target_cloud_E"][()], demo["obs/target_raw_count"][()]
    X_WE, actions = demo["obs/X_WE"][()], demo["actions"][()]
    memory, errors, logits = policy.initial_memory(), [], []
    for t in range(len(X_WE)):
        obs = Observation(
            target_cloud_E=clouds[t],
            target_raw_count=int(raw[t]),
            X_WE=RigidTransform(X_WE[t]),
            step=t,
        )
        a, logit, memory = policy.act(obs, memory)
        errors.append(np.linalg.norm(a.translation() - actions[t, :3, 3]))
        logits.append(float(logit))
    t_demo = actions[:-1, :3, 3]  # the last step is the gripper's (identity)
    errors = 1e3 * np.array(errors[:-1])
    sideways = np.linalg.norm(t_demo[:, :2], axis=1) > np.abs(t_demo[:, 2])
    crossed = np.flatnonzero(np.array(logits) > 0)

    def mean(mask):
        return round(float(errors[mask].mean()), 2) if mask.any() else None

    return {
        "steps_demo": len(X_WE),
        "translation_error_mm": mean(np.ones_like(sideways)),
        "sideways_steps": int(sideways.sum()),
        "error_sideways_mm": mean(sideways),
        "error_forward_mm": mean(~sideways),
        "logit_first_above_0_at": int(crossed[0]) if len(crossed) else -1,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", required=True)
    parser.add_argument("--data", required=True, help="the demo run replayed")
    parser.add_argument("--indices", required=True, help="comma-separated demo indices")
    parser.add_argument("--weights", default="best", choices=["best", "last"])
    parser.add_argument("--logit-offset", type=float, default=0.0)
    parser.add_argument("--teacher-forcing", action="store_true")
    args = parser.parse_args()
    data = Path(args.data).expanduser()
    manifest = read_manifest(data)
    if manifest is None:
        raise SystemExit(f"{data}: not a demo dataset (no manifest.json)")
    run = manifest["config"]
    shard_of = {i: s["file"] for s in manifest["shards"] for i in s["indices"]}
    policy = LoggedPolicy(
        BCSkillPolicy(Path(args.checkpoint).expanduser(), weights=args.weights),
        args.logit_offset,
    )
    for index in (int(i) for i in args.indices.split(",")):
        if index not in shard_of:
            raise SystemExit(f"{data}: demo {index} is not in the dataset")
        if args.teacher_forcing:
            with h5py.File(data / shard_of[index]) as f:
                row = teacher_forced(policy, f[f"data/demo_{index}"])
            print(json.dumps({"index": index, **row}), flush=True)
            continue
        spec = EpisodeSpec(
            task=run["task"],
            index=index,
            seed=episode_seed(run["seed"], index),
            split=run["split"],
        )
        record = run_oracle_episode(spec, policy=policy)
        with h5py.File(data / shard_of[index]) as f:
            X_demo = f[f"data/demo_{index}/obs/X_WE"][()]
        row = {
            "index": index,
            "object": record.object_source,
            "success": record.success,
            "failure_reason": record.failure_reason,
            "steps_learnt": record.num_steps,
            "steps_demo": len(X_demo),
            **compare(X_demo, record.X_WE),
            "last_logits": [round(v, 2) for v in policy.logits[-5:]],
        }
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
