"""A trained affordance checkpoint as a scorer of configurations for a scene
observation: the scene is encoded once, then any batch of configurations is scored,
with the score's gradient in q (what the start optimiser and the AffordanceScorer
LeafSystem use)."""

from pathlib import Path

import numpy as np
import torch

from w2s_drake.affordance.network import AffordanceNetwork, SceneEncoding
from w2s_drake.affordance.training import AffordanceTrainConfig, scene_inputs
from w2s_drake.learning import checkpoint as ckpt
from w2s_drake.learning.pointnet2 import SamplingIndices


class AffordanceModel:
    """Loads a checkpoint directory written by ``train_affordance``.

    Args:
        checkpoint_dir: the directory.
        weights: "best" (lowest validation loss, default) or "last".
        num_threads: torch threads to set (None: leave torch's setting).
        network: an untrained network of this config instead (tests, benchmarks).

    Raises:
        CheckpointError: a file is missing, truncated or of another network.
    """

    def __init__(
        self,
        checkpoint_dir: Path | None = None,
        *,
        weights: str = "best",
        num_threads: int | None = None,
        network: AffordanceNetwork | None = None,
    ):
        if network is None:
            if weights not in ("best", "last"):
                raise ValueError(f"weights: 'best' or 'last', got {weights!r}")
            self.config = ckpt.load_config(Path(checkpoint_dir), AffordanceTrainConfig)
            network = AffordanceNetwork(self.config.network)
            name = ckpt.BEST_WEIGHTS if weights == "best" else ckpt.WEIGHTS
            ckpt.load_weights(Path(checkpoint_dir) / name, network)
        self.network = network.eval()
        self.task = getattr(getattr(self, "config", None), "task", None)
        if num_threads is not None:
            torch.set_num_threads(num_threads)

    def encode(self, target_W: np.ndarray, obstacles_W: np.ndarray) -> SceneEncoding:
        """The scene's SA features (computed once per observation; world frame, m)."""
        target, obstacles, ts, os_ = scene_inputs(
            target_W, obstacles_W, self.network.config
        )

        def batched(s: SamplingIndices) -> SamplingIndices:
            return SamplingIndices(*(torch.as_tensor(x)[None] for x in s.fields()))

        with torch.no_grad():
            return self.network.encode_scene(
                torch.as_tensor(target)[None],
                torch.as_tensor(obstacles)[None],
                batched(ts),
                batched(os_),
            )

    def logits(self, encoding: SceneEncoding, Q: np.ndarray) -> np.ndarray:
        """Logits of configurations Q (B, 7) for one encoded scene: (B,)."""
        q = torch.as_tensor(np.asarray(Q, np.float32).reshape(-1, 7))
        with torch.no_grad():
            return self.network.score(
                encoding, q, torch.zeros(len(q), dtype=torch.long)
            ).numpy()

    def logits_and_gradients(
        self, encoding: SceneEncoding, Q: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Logits (B,) and d logit / d q (B, 7) of configurations Q (B, 7)."""
        q = torch.as_tensor(np.asarray(Q, np.float32).reshape(-1, 7)).requires_grad_(
            True
        )
        logits = self.network.score(encoding, q, torch.zeros(len(q), dtype=torch.long))
        (grad,) = torch.autograd.grad(logits.sum(), q)
        return logits.detach().numpy().astype(float), grad.numpy().astype(float)


def probability(logit: np.ndarray) -> np.ndarray:
    """The score: sigmoid of the logit."""
    return 1.0 / (1.0 + np.exp(-np.asarray(logit, float)))
