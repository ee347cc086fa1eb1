"""Behaviour-cloning samples from demonstration datasets, for the LSTM policy.

Each demo step becomes: the target cloud in E_t resampled to the network's N points by
FPS (``step_cloud``: the same function the deployed policy uses), a "nothing seen"
flag, the FPS / ball-query indices of both Set Abstraction layers (computed once here;
they do not depend on the weights), the expert action a_t, its joint deltas
(``joint_deltas``: what a joint-space policy learns) and the gripper label.

Training is truncated back-propagation through time: a batch is B whole episodes,
padded to the longest; ``Batch.chunks(L)`` cuts it into consecutive chunks of L steps
and the trainer carries the (detached) LSTM state from one chunk to the next, so the
state at every step is the one deployment would have, while gradients flow back at
most L steps.
"""

import dataclasses as dc
from collections.abc import Iterable, Iterator, Sequence

import numpy as np
import torch
from tqdm import tqdm

from w2s_drake.datasets.episode import EpisodeRecord
from w2s_drake.learning.pointnet2 import SamplingIndices, compute_sampling, fps_indices
from w2s_drake.learning.policy_network import PolicyNetworkConfig


@dc.dataclass
class ActionNormalisation:
    """Per-axis mean and standard deviation of the expert translations, m.

    The network's translation head predicts (t - mean) / std.
    """

    translation_mean: list[float] = dc.field(default_factory=lambda: [0.0] * 3)
    translation_std: list[float] = dc.field(default_factory=lambda: [1.0] * 3)
    # Of the joint deltas, rad (a joint-space policy's; empty otherwise).
    joint_mean: list[float] = dc.field(default_factory=list)
    joint_std: list[float] = dc.field(default_factory=list)

    def __post_init__(self):
        if len(self.translation_mean) != 3 or len(self.translation_std) != 3:
            raise ValueError(f"ActionNormalisation needs 3 axes: {self}")
        if min(self.translation_std) <= 0:
            raise ValueError(f"ActionNormalisation: std must be > 0: {self}")
        if len(self.joint_mean) not in (0, 7) or len(self.joint_std) != len(
            self.joint_mean
        ):
            raise ValueError(f"ActionNormalisation needs 0 or 7 joints: {self}")
        if self.joint_std and min(self.joint_std) <= 0:
            raise ValueError(f"ActionNormalisation: joint std must be > 0: {self}")

    @staticmethod
    def from_records(
        records: Sequence, *, joint: bool = False
    ) -> "ActionNormalisation":
        """Statistics of every step's translation (a floor of 1 mm on the std), of
        EpisodeRecords or EpisodeSamples (anything with (T, 4, 4) ``actions``);
        with ``joint`` also of EpisodeSamples' joint deltas (a floor of 1 mrad)."""
        t = np.concatenate([np.asarray(r.actions)[:, :3, 3] for r in records])
        joints = {}
        if joint:
            dq = np.concatenate([np.asarray(r.joint_actions) for r in records])
            joints = {
                "joint_mean": [float(v) for v in dq.mean(0)],
                "joint_std": [float(v) for v in np.maximum(dq.std(0), 1e-3)],
            }
        return ActionNormalisation(
            translation_mean=[float(v) for v in t.mean(0)],
            translation_std=[float(v) for v in np.maximum(t.std(0), 1e-3)],
            **joints,
        )

    def denormalise_joints(self, joint_delta: torch.Tensor) -> torch.Tensor:
        """Network units -> radians. Shapes: (..., 7) -> (..., 7)."""
        if not self.joint_mean:
            raise ValueError("ActionNormalisation: no joint statistics (an ee policy)")
        like = {"dtype": joint_delta.dtype, "device": joint_delta.device}
        mean = torch.tensor(self.joint_mean, **like)
        std = torch.tensor(self.joint_std, **like)
        return joint_delta * std + mean

    def denormalise(self, translation: torch.Tensor) -> torch.Tensor:
        """Network units -> metres. Shapes: (..., 3) -> (..., 3)."""
        like = {"dtype": translation.dtype, "device": translation.device}
        mean = torch.tensor(self.translation_mean, **like)
        std = torch.tensor(self.translation_std, **like)
        return translation * std + mean


def step_cloud(
    cloud_E: np.ndarray, raw_count: int, num_points: int
) -> tuple[np.ndarray, bool]:
    """The network's input for one step: (points, nothing seen).

    A cloud the camera saw nothing of (raw_count 0, or no points) becomes N zeros and
    the flag; otherwise FPS picks N points (repeating them if there are fewer).

    Shapes:
        cloud_E: (n, 3) -> points (num_points, 3) float32.
    """
    cloud_E = np.asarray(cloud_E, dtype=np.float32).reshape(-1, 3)
    if raw_count <= 0 or len(cloud_E) == 0:
        return np.zeros((num_points, 3), np.float32), True
    return cloud_E[fps_indices(cloud_E, num_points)], False


def joint_deltas(q: np.ndarray) -> np.ndarray:
    """dq_t = q[t+1] - q[t] of (T, 7) joint angles, zero at the last step (rad):
    the joint-space action of a demonstration, from its measured joint angles.

    Shapes: (T, 7) -> (T, 7) float32."""
    q = np.asarray(q, float).reshape(-1, 7)
    out = np.zeros_like(q)
    out[:-1] = q[1:] - q[:-1]
    return out.astype(np.float32)


@dc.dataclass
class EpisodeSamples:
    """The cached network inputs and targets of one episode (T steps).

    Shapes:
        points: (T, N, 3) float32; empty: (T,) bool; sampling: int16 arrays with
        leading axis T; actions: (T, 4, 4) float32; joint_actions: (T, 7)
        float32; gripper: (T,) float32.
    """

    points: np.ndarray
    empty: np.ndarray
    sampling: SamplingIndices
    actions: np.ndarray
    joint_actions: np.ndarray
    gripper: np.ndarray
    # Which object the demo is of ("category/index"): for splitting by object.
    object_key: str = ""

    @property
    def num_steps(self) -> int:
        return len(self.points)

    @staticmethod
    def from_record(
        record: EpisodeRecord, config: PolicyNetworkConfig
    ) -> "EpisodeSamples":
        points, empty, sampling = [], [], []
        for cloud, raw in zip(
            record.target_cloud_E, record.target_raw_count, strict=True
        ):
            p, e = step_cloud(cloud, int(raw), config.num_points)
            points.append(p)
            empty.append(e)
            sampling.append(compute_sampling(p, config.sa1, config.sa2))
        stacked = SamplingIndices(
            *(
                np.stack([getattr(s, f) for s in sampling]).astype(np.int16)
                for f in SamplingIndices.FIELDS
            )
        )
        return EpisodeSamples(
            points=np.stack(points),
            empty=np.array(empty, dtype=bool),
            sampling=stacked,
            actions=np.asarray(record.actions, np.float32),
            joint_actions=joint_deltas(record.q),
            gripper=np.asarray(record.gripper, np.float32),
            object_key=object_key(record.object_source),
        )


def object_key(object_source: str) -> str:
    """ "category/index" of a library provenance "category/index/seed"."""
    return "/".join(object_source.split("/")[:2])


def build_samples(
    records: Iterable[EpisodeRecord],
    config: PolicyNetworkConfig,
    *,
    progress: bool = False,
    total: int | None = None,
) -> list[EpisodeSamples]:
    """EpisodeSamples of every record (FPS and grouping computed here, once).

    ``records`` may be a generator (a dataset read one demo at a time), so only the
    samples stay in memory; ``total`` sizes the progress bar.
    """
    it = tqdm(records, desc="sampling", unit="demo", disable=not progress, total=total)
    return [EpisodeSamples.from_record(r, config) for r in it]


def split_by_object(
    samples: Sequence[EpisodeSamples], val_fraction: float, rng: np.random.Generator
) -> tuple[list[int], list[int]]:
    """(train, validation) episode positions, holding out whole objects.

    With one object only, episodes are held out instead. At least one episode is kept
    for training; ``val_fraction`` 0 gives no validation episodes.
    """
    if not 0 <= val_fraction < 1:
        raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction}")
    n = len(samples)
    if n == 0 or val_fraction == 0:
        return list(range(n)), []
    keys = sorted({s.object_key for s in samples})
    if len(keys) > 1:
        n_val = min(len(keys) - 1, max(1, round(val_fraction * len(keys))))
        held = set(rng.permutation(keys)[:n_val].tolist())
        val = [i for i, s in enumerate(samples) if s.object_key in held]
    else:
        n_val = min(n - 1, max(1, round(val_fraction * n)))
        val = sorted(rng.permutation(n)[:n_val].tolist())
    train = [i for i in range(n) if i not in set(val)]
    return train, val


@dc.dataclass
class Batch:
    """B episodes padded to T steps; ``mask`` marks the real steps.

    Shapes:
        points: (B, T, N, 3); empty, mask: (B, T) bool; sampling: int64 with leading
        (B, T); actions: (B, T, 4, 4); joint_actions: (B, T, 7); gripper: (B, T).
    """

    points: torch.Tensor
    empty: torch.Tensor
    sampling: SamplingIndices
    actions: torch.Tensor
    joint_actions: torch.Tensor
    gripper: torch.Tensor
    mask: torch.Tensor

    @staticmethod
    def collate(episodes: Sequence[EpisodeSamples]) -> "Batch":
        T = max(e.num_steps for e in episodes)

        def pad(get, fill=0):
            arrays = [get(e) for e in episodes]
            out = np.full((len(arrays), T, *arrays[0].shape[1:]), fill, arrays[0].dtype)
            for i, a in enumerate(arrays):
                out[i, : len(a)] = a
            return torch.from_numpy(out)

        # Padded steps get identity actions, so their (masked) loss is finite.
        eye = np.eye(4, dtype=np.float32)
        actions = pad(lambda e: e.actions)
        for i, e in enumerate(episodes):
            actions[i, e.num_steps :] = torch.from_numpy(eye)
        return Batch(
            points=pad(lambda e: e.points),
            empty=pad(lambda e: e.empty, True),
            sampling=SamplingIndices(
                *(
                    pad(lambda e, f=f: getattr(e.sampling, f)).long()
                    for f in SamplingIndices.FIELDS
                )
            ),
            actions=actions,
            joint_actions=pad(lambda e: e.joint_actions),
            gripper=pad(lambda e: e.gripper),
            mask=pad(lambda e: np.ones(e.num_steps, bool), False),
        )

    def to(self, device: str) -> "Batch":
        """The batch on ``device``."""
        return Batch(
            points=self.points.to(device),
            empty=self.empty.to(device),
            sampling=SamplingIndices(*(x.to(device) for x in self.sampling.fields())),
            actions=self.actions.to(device),
            joint_actions=self.joint_actions.to(device),
            gripper=self.gripper.to(device),
            mask=self.mask.to(device),
        )

    def chunks(self, length: int) -> Iterator["Batch"]:
        """Consecutive time slices of at most ``length`` steps."""
        T = self.points.shape[1]
        for start in range(0, T, length):
            sl = slice(start, start + length)
            yield Batch(
                points=self.points[:, sl],
                empty=self.empty[:, sl],
                sampling=SamplingIndices(
                    *(getattr(self.sampling, f)[:, sl] for f in SamplingIndices.FIELDS)
                ),
                actions=self.actions[:, sl],
                joint_actions=self.joint_actions[:, sl],
                gripper=self.gripper[:, sl],
                mask=self.mask[:, sl],
            )
