"""The generative baseline's start chooser (shared/paper/ §4.2): sample starts from
the CVAE for the observed scene, keep those that pass the start sampler's checks in
the known geometry (collision-free with its margin, inside the joint limits by its
margin, the wrist camera on the target at a distance and angle of the skill's
widened start domain, enough target pixels: skills/start_sampler.StartSampler.check),
likeliest first (the CVAE's negative ELBO of each sample), for the planner to try in
turn like the other choosers' starts."""

import collections
import dataclasses as dc

import numpy as np

from w2s_drake.baselines.cvae_model import CVAEModel
from w2s_drake.skills.start_sampler import NoStartError, StartSampler


@dc.dataclass
class CVAEChooserConfig:
    """How many starts the CVAE proposes and how they are ordered."""

    # Starts sampled from the CVAE for the scene.
    samples: int = 64
    # "nelbo": likeliest under the CVAE first; "sampled": in the order drawn.
    order: str = "nelbo"

    def __post_init__(self):
        if self.samples < 1:
            raise ValueError(
                f"CVAEChooserConfig.samples: must be >= 1, got {self.samples}"
            )
        if self.order not in ("nelbo", "sampled"):
            raise ValueError(
                f"CVAEChooserConfig.order: {self.order!r} not nelbo/sampled"
            )


@dc.dataclass
class CVAEChoice:
    """The starts kept, best first: q (rad) and its negative ELBO (nats), and what
    the checks rejected."""

    starts: list[tuple[np.ndarray, float]]
    sampled: int
    rejections: collections.Counter

    def summary(self) -> str:
        reasons = ", ".join(f"{k} {v}" for k, v in self.rejections.most_common())
        return (
            f"{len(self.starts)} of {self.sampled} CVAE starts kept "
            f"(rejected: {reasons or '-'})"
        )


def choose_cvae_starts(
    *,
    model: CVAEModel,
    sampler: StartSampler,
    target_W: np.ndarray,
    obstacles_W: np.ndarray,
    keep: int,
    rng: np.random.Generator,
    config: CVAEChooserConfig | None = None,
) -> CVAEChoice:
    """Up to ``keep`` starts from the CVAE for the observed scene that pass the
    sampler's checks, best first (see the module docstring).

    Raises:
        NoStartError: not one sample passed; the message counts the reasons.
    """
    config = config or CVAEChooserConfig()
    if keep < 1:
        raise ValueError(f"keep: must be >= 1, got {keep}")
    condition = model.condition(target_W, obstacles_W)
    Q = model.sample(condition, config.samples, rng)
    nelbo = model.nelbo(condition, Q, rng)
    order = np.argsort(nelbo, kind="stable") if config.order == "nelbo" else None
    rejections: collections.Counter = collections.Counter()
    starts = []
    for i in order if order is not None else range(len(Q)):
        reason, sample = sampler.check(Q[i])
        if sample is None:
            rejections[reason] += 1
            continue
        starts.append((sample.q, float(nelbo[i])))
        if len(starts) == keep:
            break
    choice = CVAEChoice(starts, config.samples, rejections)
    if not starts:
        raise NoStartError(
            f"no CVAE start in the env type {sampler.scene.env_type} scene: "
            + choice.summary()
        )
    return choice
