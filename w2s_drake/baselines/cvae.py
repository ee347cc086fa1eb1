"""The generative baseline's network (shared/paper/ §4.2 and the supplementary's
baselines): a Conditional Variational Auto-Encoder over successful start
configurations, conditioned on the scene observation.

The seed says only that it trains "a Conditional Variational Auto Encoder (CVAE) [10]
capable of capturing such [multimodal] distributions"; the CVAE of the structured
output literature (Sohn et al. 2015) has three networks, and so does this one:

- the scene encoder: the affordance network's PointNet++ Set Abstraction stacks
  (the same layers and sizes as ``affordance_preset``, parameter names included, so
  a trained affordance checkpoint's SA weights load into them: ``load_sa_weights``),
  one for the target cloud and one for the obstacle cloud, each closed by a global
  PointNet layer over the SA2 centres' features *and positions* (so the condition
  knows where the target is, not only its shape), concatenated: the condition c.
  With the SA stacks frozen (training's default, from the shipped affordance model)
  their outputs are computed once per scene and only the rest is trained;
- the recognition network q(z | q_start, c) and the conditional prior p(z | c),
  diagonal Gaussians (``prior="standard"`` replaces the prior network by N(0, I));
- the decoder p(q_start | z, c): a diagonal Gaussian in the joint-limit box's unit
  coordinates whose mean is a tanh, so every decoded start lies inside the shipped
  Panda's joint limits shrunk by ``limit_margin_rad`` (the start sampler's margin),
  with one learnt standard deviation per joint.

The loss is the negative ELBO with a KL weight (``beta``): the decoder's negative
log-likelihood of the start plus beta * KL(q(z | q, c) || p(z | c)), in nats per
start. Sampling draws z from the prior and takes the decoder's mean.

Shapes (S scenes, B starts, L the latent size):
    encode_sa: target_W (S, Nt, 3), obstacles_W (S, No, 3) m and their
        SamplingIndices with leading axis S -> SAFeatures (S, M, F) / (S, M, 3).
    condition: SAFeatures -> c (S, condition_width); encode_scene: both.
    loss: c (S, F), q (B, 7) rad, scene (B,) long -> CVAELoss of (B,) tensors.
    sample: c (S, F), scene (B,) -> q (B, 7) rad.
"""

# No ``from __future__ import annotations``: Drake's YAML reader needs real types.
import dataclasses as dc
import math
from pathlib import Path

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file
from torch import nn

from w2s_drake.affordance.network import sa_stacks
from w2s_drake.learning.pointnet2 import (
    GlobalAbstraction,
    SamplingIndices,
    SetAbstraction,
    SetAbstractionConfig,
    mlp,
)
from w2s_drake.robot import panda

PRESET_NAMES = ("cpu", "paper")
PRIORS = ("conditional", "standard")


@dc.dataclass
class CVAEConfig:
    """Sizes of the CVAE. Round-trips through YAML."""

    # Preset this config came from ("cpu", "paper" or "custom").
    preset: str = "cpu"
    # Cloud sizes the network takes (the scene observation's, as the affordance's).
    target_points: int = 512
    obstacle_points: int = 1024
    # The SA stacks: the affordance network's cpu preset.
    target_sa1: SetAbstractionConfig = dc.field(
        default_factory=lambda: sa_stacks("cpu")["target_sa1"]
    )
    target_sa2: SetAbstractionConfig = dc.field(
        default_factory=lambda: sa_stacks("cpu")["target_sa2"]
    )
    obstacle_sa1: SetAbstractionConfig = dc.field(
        default_factory=lambda: sa_stacks("cpu")["obstacle_sa1"]
    )
    obstacle_sa2: SetAbstractionConfig = dc.field(
        default_factory=lambda: sa_stacks("cpu")["obstacle_sa2"]
    )
    # Width of each cloud's pooled embedding (the condition is twice this).
    scene_width: int = 64
    # Hidden width of the recognition, prior and decoder MLPs (two layers each).
    hidden: int = 128
    # Latent size L.
    latent: int = 4
    # "conditional": a prior network p(z | c); "standard": N(0, I).
    prior: str = "conditional"
    # Decoded starts lie inside the joint limits shrunk by this, rad.
    limit_margin_rad: float = 0.1
    # The decoder's per-joint standard deviation (unit coordinates) is at least this.
    min_std: float = 0.01
    # Positions are divided by this before the network, m.
    position_scale_m: float = 0.1

    def __post_init__(self):
        if self.preset not in (*PRESET_NAMES, "custom"):
            raise ValueError(f"CVAEConfig.preset: {self.preset!r} unknown")
        if self.prior not in PRIORS:
            raise ValueError(f"CVAEConfig.prior: {self.prior!r} not in {PRIORS}")
        for name in ("scene_width", "hidden", "latent"):
            if getattr(self, name) < 1:
                raise ValueError(f"CVAEConfig.{name}: must be >= 1")
        for cloud in ("target", "obstacle"):
            sa1, sa2 = getattr(self, f"{cloud}_sa1"), getattr(self, f"{cloud}_sa2")
            points = getattr(self, f"{cloud}_points")
            if not sa2.centres <= sa1.centres <= points:
                raise ValueError(
                    f"CVAEConfig.{cloud}: need sa2.centres <= sa1.centres <= "
                    f"{cloud}_points, got {sa2.centres}, {sa1.centres}, {points}"
                )
        half = (panda.Q_UPPER - panda.Q_LOWER) / 2
        if not 0 <= self.limit_margin_rad < min(half):
            raise ValueError(
                f"CVAEConfig.limit_margin_rad: {self.limit_margin_rad} must be in "
                f"[0, {min(half):.3f})"
            )
        if not 0 < self.min_std < 1 or self.position_scale_m <= 0:
            raise ValueError("CVAEConfig: need 0 < min_std < 1, position_scale_m > 0")

    @property
    def condition_width(self) -> int:
        return 2 * self.scene_width


def cvae_preset(name: str, **overrides) -> CVAEConfig:
    """``cpu`` (default; narrow, for 2 cores) or ``paper`` (the affordance network's
    paper-sized SA stacks, 256-d embeddings, 512-wide MLPs, 8 latents)."""
    if name == "cpu":
        return CVAEConfig(**overrides)
    if name == "paper":
        sizes = dict(
            preset="paper",
            **sa_stacks("paper"),
            scene_width=256,
            hidden=512,
            latent=8,
        )
        return CVAEConfig(**{**sizes, **overrides})
    raise ValueError(f"unknown preset {name!r}; known: {PRESET_NAMES}")


@dc.dataclass
class SAFeatures:
    """SA2 features and centres of S scenes' clouds.

    Shapes: target_x (S, Mt, Ft), target_pos (S, Mt, 3) m; obstacle_* likewise.
    """

    target_x: torch.Tensor
    target_pos: torch.Tensor
    obstacle_x: torch.Tensor
    obstacle_pos: torch.Tensor


@dc.dataclass
class CVAELoss:
    """Per-start terms of the loss (nats): total = nll + beta * kl."""

    total: torch.Tensor
    nll: torch.Tensor
    kl: torch.Tensor


def _gaussian_head(width_in: int, hidden: int, out: int) -> nn.Sequential:
    return nn.Sequential(*mlp([width_in, hidden, hidden]), nn.Linear(hidden, 2 * out))


def _split(h: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Mean and log-variance of a diagonal Gaussian head (log-variance bounded so
    exp stays finite early in training)."""
    mu, log_var = h.chunk(2, dim=-1)
    return mu, log_var.clamp(-12.0, 8.0)


class StartCVAE(nn.Module):
    """The CVAE of the module docstring."""

    def __init__(self, config: CVAEConfig):
        super().__init__()
        self.config = config
        c, h, L = config.condition_width, config.hidden, config.latent
        w, scale = config.scene_width, config.position_scale_m
        # Named as AffordanceNetwork's, so its SA weights load (load_sa_weights).
        self.target_sa = nn.ModuleList(
            [
                SetAbstraction(0, config.target_sa1, scale),
                SetAbstraction(config.target_sa1.widths[-1], config.target_sa2, scale),
            ]
        )
        self.obstacle_sa = nn.ModuleList(
            [
                SetAbstraction(0, config.obstacle_sa1, scale),
                SetAbstraction(
                    config.obstacle_sa1.widths[-1], config.obstacle_sa2, scale
                ),
            ]
        )
        self.target_pool = GlobalAbstraction(config.target_sa2.widths[-1], [w, w])
        self.obstacle_pool = GlobalAbstraction(config.obstacle_sa2.widths[-1], [w, w])
        self.recognition = _gaussian_head(7 + c, h, L)
        self.prior_net = (
            _gaussian_head(c, h, L) if config.prior == "conditional" else None
        )
        self.decoder = nn.Sequential(*mlp([L + c, h, h]), nn.Linear(h, 7))
        # log sigma per joint in unit coordinates; sigma = min_std + softplus(.).
        self.decoder_std = nn.Parameter(torch.full((7,), -1.0))
        m = config.limit_margin_rad
        lower = torch.as_tensor(panda.Q_LOWER + m, dtype=torch.float32)
        upper = torch.as_tensor(panda.Q_UPPER - m, dtype=torch.float32)
        self.register_buffer("q_mid", (upper + lower) / 2)
        self.register_buffer("q_half", (upper - lower) / 2)

    # --- coordinates ----------------------------------------------------------------
    def to_unit(self, q: torch.Tensor) -> torch.Tensor:
        """Joint angles (rad) -> the shrunk limit box's coordinates, [-1, 1] inside."""
        return (q - self.q_mid) / self.q_half

    def from_unit(self, u: torch.Tensor) -> torch.Tensor:
        return self.q_mid + self.q_half * u

    # --- the condition --------------------------------------------------------------
    def encode_sa(
        self,
        target_W: torch.Tensor,
        obstacles_W: torch.Tensor,
        target_sampling: SamplingIndices,
        obstacle_sampling: SamplingIndices,
    ) -> SAFeatures:
        """Both clouds' SA2 features and centres (world, m), as the affordance
        network's ``encode_scene``."""
        scale = self.config.position_scale_m

        def encode(stack, points, s):
            x, pos = stack[0](None, points / scale, s.centres1, s.groups1)
            x, pos = stack[1](x, pos, s.centres2, s.groups2)
            return x, pos * scale

        tx, tpos = encode(self.target_sa, target_W, target_sampling)
        ox, opos = encode(self.obstacle_sa, obstacles_W, obstacle_sampling)
        return SAFeatures(tx, tpos, ox, opos)

    def condition(self, sa: SAFeatures) -> torch.Tensor:
        """The condition c (S, condition_width) of S scenes' SA features."""
        scale = self.config.position_scale_m
        return torch.cat(
            [
                self.target_pool(sa.target_x, sa.target_pos / scale),
                self.obstacle_pool(sa.obstacle_x, sa.obstacle_pos / scale),
            ],
            -1,
        )

    def encode_scene(self, target_W, obstacles_W, target_sampling, obstacle_sampling):
        """The condition c (S, condition_width) of S scenes' clouds (world, m)."""
        return self.condition(
            self.encode_sa(target_W, obstacles_W, target_sampling, obstacle_sampling)
        )

    def sa_parameters(self) -> list[nn.Parameter]:
        """The SA stacks' parameters (frozen when initialised from an affordance
        model)."""
        return [*self.target_sa.parameters(), *self.obstacle_sa.parameters()]

    # --- the distributions ----------------------------------------------------------
    def prior(self, c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Mean and log-variance of p(z | c): (B, L) each."""
        if self.prior_net is None:
            zeros = c.new_zeros(c.shape[0], self.config.latent)
            return zeros, zeros
        return _split(self.prior_net(c))

    def posterior(self, q: torch.Tensor, c: torch.Tensor):
        """Mean and log-variance of q(z | q, c): (B, L) each."""
        return _split(self.recognition(torch.cat([self.to_unit(q), c], -1)))

    def decode(self, z: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        """The decoder's mean in unit coordinates, (B, 7) in (-1, 1)."""
        return torch.tanh(self.decoder(torch.cat([z, c], -1)))

    def std(self) -> torch.Tensor:
        """The decoder's standard deviation per joint, unit coordinates (7,)."""
        return self.config.min_std + nn.functional.softplus(self.decoder_std)

    def nll(self, q: torch.Tensor, z: torch.Tensor, c: torch.Tensor) -> torch.Tensor:
        """-log p(q | z, c) (B,), nats, of the Gaussian in unit coordinates."""
        sigma = self.std()
        err = (self.to_unit(q) - self.decode(z, c)) / sigma
        return (0.5 * err**2 + torch.log(sigma) + 0.5 * math.log(2 * math.pi)).sum(-1)

    # --- the loss and sampling ------------------------------------------------------
    def loss(
        self,
        c: torch.Tensor,
        q: torch.Tensor,
        scene: torch.Tensor,
        *,
        beta: float = 1.0,
        generator: torch.Generator | None = None,
    ) -> CVAELoss:
        """The negative ELBO of starts q (B, 7) in scenes ``scene`` of c, one
        reparameterised z per start."""
        c = c[scene]
        mu_q, lv_q = self.posterior(q, c)
        mu_p, lv_p = self.prior(c)
        eps = torch.randn(mu_q.shape, generator=generator, dtype=mu_q.dtype)
        z = mu_q + torch.exp(0.5 * lv_q) * eps
        nll = self.nll(q, z, c)
        # KL of two diagonal Gaussians, summed over the latents.
        kl = 0.5 * (
            lv_p - lv_q + (torch.exp(lv_q) + (mu_q - mu_p) ** 2) / torch.exp(lv_p) - 1
        ).sum(-1)
        return CVAELoss(nll + beta * kl, nll, kl)

    def sample(
        self,
        c: torch.Tensor,
        scene: torch.Tensor,
        *,
        generator: torch.Generator | None = None,
    ) -> torch.Tensor:
        """Starts (B, 7) rad: z from the prior of each scene, the decoder's mean."""
        c = c[scene]
        mu, log_var = self.prior(c)
        eps = torch.randn(mu.shape, generator=generator, dtype=mu.dtype)
        return self.from_unit(self.decode(mu + torch.exp(0.5 * log_var) * eps, c))


SA_FIELDS = (
    "target_points",
    "obstacle_points",
    "target_sa1",
    "target_sa2",
    "obstacle_sa1",
    "obstacle_sa2",
    "position_scale_m",
)


def load_sa_weights(model: StartCVAE, affordance_dir: Path) -> None:
    """Copies a trained affordance checkpoint's SA stacks (best weights) into
    ``model``.

    Raises:
        ValueError: one line: the checkpoint is unreadable, or its SA layers or
            cloud sizes differ from the CVAE's.
    """
    from w2s_drake.affordance.training import AffordanceTrainConfig
    from w2s_drake.learning import checkpoint as ckpt

    affordance_dir = Path(affordance_dir).expanduser()
    network = ckpt.load_config(affordance_dir, AffordanceTrainConfig).network
    differ = [f for f in SA_FIELDS if getattr(network, f) != getattr(model.config, f)]
    if differ:
        raise ValueError(
            f"{affordance_dir}: its SA layers differ from the CVAE's in "
            f"{', '.join(differ)} (use the same preset)"
        )
    path = affordance_dir / ckpt.BEST_WEIGHTS
    try:
        tensors = load_file(str(path))
    except (OSError, SafetensorError) as e:
        raise ValueError(f"{path}: not a readable safetensors file ({e})") from None
    prefixes = ("target_sa.", "obstacle_sa.")
    sa = {k: v for k, v in tensors.items() if k.startswith(prefixes)}
    own = {k for k in model.state_dict() if k.startswith(prefixes)}
    if set(sa) != own:
        raise ValueError(f"{path}: its SA tensors do not match the CVAE's")
    model.load_state_dict(sa, strict=False)
