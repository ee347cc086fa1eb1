"""A trained CVAE checkpoint (baselines/cvae_training.py) as a generator of start
configurations for a scene observation: the scene is encoded once, then starts are
sampled from the prior and decoded, and any start can be scored by its negative
ELBO (a bound on -log p(q | scene): lower is likelier under the model)."""

from pathlib import Path

import numpy as np
import torch

from w2s_drake.affordance.training import scene_inputs
from w2s_drake.baselines.cvae import StartCVAE
from w2s_drake.baselines.cvae_training import CVAETrainConfig
from w2s_drake.learning import checkpoint as ckpt
from w2s_drake.learning.pointnet2 import SamplingIndices


def _generator(rng: np.random.Generator) -> torch.Generator:
    """A torch generator seeded from the caller's numpy rng (one draw of it)."""
    return torch.Generator().manual_seed(int(rng.integers(2**63 - 1)))


class CVAEModel:
    """Loads a checkpoint directory written by ``train_cvae``.

    Args:
        checkpoint_dir: the directory.
        weights: "best" (lowest validation negative ELBO, default) or "last".
        network: an untrained network instead (tests).

    Raises:
        CheckpointError: a file is missing, truncated or of another network.
    """

    def __init__(
        self,
        checkpoint_dir: Path | None = None,
        *,
        weights: str = "best",
        network: StartCVAE | None = None,
    ):
        self.task = None
        if network is None:
            if weights not in ("best", "last"):
                raise ValueError(f"weights: 'best' or 'last', got {weights!r}")
            config = ckpt.load_config(Path(checkpoint_dir), CVAETrainConfig)
            network = StartCVAE(config.network)
            name = ckpt.BEST_WEIGHTS if weights == "best" else ckpt.WEIGHTS
            ckpt.load_weights(Path(checkpoint_dir) / name, network)
            self.task = config.task
        self.network = network.eval()

    @torch.no_grad()
    def condition(self, target_W: np.ndarray, obstacles_W: np.ndarray) -> torch.Tensor:
        """The scene's condition (1, F), from its observation (world frame, m)."""
        target, obstacles, ts, os_ = scene_inputs(
            target_W, obstacles_W, self.network.config
        )

        def batched(s: SamplingIndices) -> SamplingIndices:
            return SamplingIndices(*(torch.as_tensor(x)[None] for x in s.fields()))

        return self.network.encode_scene(
            torch.as_tensor(target)[None],
            torch.as_tensor(obstacles)[None],
            batched(ts),
            batched(os_),
        )

    @torch.no_grad()
    def sample(
        self, condition: torch.Tensor, n: int, rng: np.random.Generator
    ) -> np.ndarray:
        """n starts (n, 7) rad for the scene of ``condition``, inside the joint
        limits by the network's margin."""
        if n < 1:
            raise ValueError(f"n: must be >= 1, got {n}")
        scene = torch.zeros(n, dtype=torch.long)
        q = self.network.sample(condition, scene, generator=_generator(rng))
        return q.numpy().astype(float)

    @torch.no_grad()
    def nelbo(
        self,
        condition: torch.Tensor,
        Q: np.ndarray,
        rng: np.random.Generator,
        *,
        particles: int = 8,
    ) -> np.ndarray:
        """The negative ELBO (beta 1, nats) of starts Q (B, 7) for the scene,
        averaged over ``particles`` posterior draws: (B,)."""
        q = torch.as_tensor(np.asarray(Q, np.float32).reshape(-1, 7))
        scene = torch.zeros(len(q), dtype=torch.long)
        generator = _generator(rng)
        total = sum(
            self.network.loss(condition, q, scene, beta=1.0, generator=generator).total
            for _ in range(particles)
        )
        return (total / particles).numpy().astype(float)
