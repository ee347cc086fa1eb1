"""The methods ``w2s evaluate`` compares, by name: each is a start chooser plus the
pipeline settings it changes (w2s_drake/pipeline/), so every method runs the same
scenes, initial configuration, skill and judge, and differs only where the seed's
comparison says it should (shared/paper/ §4).

    method = METHODS["affordance-privileged"]
    config = method.pipeline_config(PipelineConfig(skill=..., affordance=...))

A baseline that chooses a start its own way (the CVAE of issue 17: chooser
``cvae``; the BC2 policies, which reach a start themselves: ``bc2-ee``,
``bc2-joint``; the end-to-end policies, which run the whole episode: ``bc-ee``,
``bc-joint``) is a ``chooser`` of the pipeline and one more entry here; an ablation is
the affordance chooser with another checkpoint (``affordance``). The methods of
issue 17 that are not built yet are listed in ``NOT_BUILT`` with what they need, so
asking for one says so in one line instead of "unknown method". A method runs
place where the place pipeline runs its chooser (pipeline.PLACE_CHOOSERS: naive
and ours); ``PLACE_MISSING`` says what each other one lacks (``check_task``).
"""

import copy
import dataclasses as dc
from typing import Optional

from w2s_drake.pipeline import CHOOSERS, PLACE_CHOOSERS, PipelineConfig

# The seed's figures (shared/paper/ §4): which methods each compares with ours.
FIGURES = {
    "fig2_end_to_end": "ours and end-to-end BC policies trained in clutter",
    "fig3_baselines": "ours and the other baselines (naive, generative, BC2)",
    "fig4_ablations": "ours with other affordance architectures",
}


@dc.dataclass(frozen=True)
class Method:
    """One evaluated method: how the start is chosen and what else it changes."""

    # Registry name, as ``--methods`` spells it.
    name: str
    # Legend label in the plots.
    label: str
    # The pipeline's start chooser (pipeline.CHOOSERS).
    chooser: str
    # Plan against the scene's own meshes instead of the perceived geometry.
    privileged_geometry: bool = False
    # Another affordance checkpoint than the run's (the ablations); None: the run's.
    affordance: Optional[str] = None
    # Our method: drawn in every figure; else the figures it is compared in.
    ours: bool = False
    figures: tuple[str, ...] = ()
    # One line for the docs and ``--methods`` help.
    description: str = ""

    def __post_init__(self):
        if self.chooser not in CHOOSERS:
            raise ValueError(f"Method {self.name}: chooser {self.chooser!r}")
        unknown = set(self.figures) - set(FIGURES)
        if unknown:
            raise ValueError(f"Method {self.name}: unknown figures {sorted(unknown)}")

    @property
    def needs_affordance(self) -> bool:
        """Whether the method scores starts with an affordance model."""
        return self.chooser == "affordance"

    @property
    def needs_bc2(self) -> str:
        """The action space of the BC2 policy the method runs ("ee", "joint"), or
        "" for none."""
        return {"bc2-ee": "ee", "bc2-joint": "joint"}.get(self.chooser, "")

    @property
    def needs_e2e(self) -> str:
        """The action space of the end-to-end policy the method runs ("ee",
        "joint"), or "" for none."""
        return {"bc-ee": "ee", "bc-joint": "joint"}.get(self.chooser, "")

    @property
    def needs_cvae(self) -> bool:
        """Whether the method samples starts from the generative baseline's CVAE."""
        return self.chooser == "cvae"

    def missing_for(self, task: str) -> str:
        """What the method lacks to run ``task`` ("" where it runs it)."""
        if task == "grasp" or self.chooser in PLACE_CHOOSERS:
            return ""
        return PLACE_MISSING[self.chooser]

    def pipeline_config(self, base: PipelineConfig) -> PipelineConfig:
        """``base`` (the run's settings, unchanged) with this method's changes."""
        config = dc.replace(
            copy.deepcopy(base),
            chooser=self.chooser,
            privileged_geometry=self.privileged_geometry,
        )
        if self.affordance is not None:
            config.affordance = self.affordance
        return config


METHODS = {
    m.name: m
    for m in (
        Method(
            name="naive",
            label="naive (sampled start)",
            chooser="naive",
            figures=("fig3_baselines",),
            description="a start from the sampler (collision-free, camera on the "
            "target) in the perceived geometry, reached by the planner, then the skill",
        ),
        Method(
            name="cvae",
            label="generative (CVAE start)",
            chooser="cvae",
            figures=("fig3_baselines",),
            description="the generative baseline: starts sampled from a conditional "
            "VAE over the rollouts' successful starts, conditioned on the scene "
            "observation; those passing the sampler's checks in the perceived "
            "geometry, likeliest first, reached by the planner, then the skill",
        ),
        Method(
            name="bc2-ee",
            label="BC2-EE",
            chooser="bc2-ee",
            figures=("fig3_baselines",),
            description="BC2 in end-effector space: one behaviour-cloned policy "
            "(end-effector pose deltas) brings the arm from its initial "
            "configuration to a start and signals the hand-over, then the skill",
        ),
        Method(
            name="bc2-joint",
            label="BC2-joint",
            chooser="bc2-joint",
            figures=("fig3_baselines",),
            description="BC2 in joint space: the same, the policy acting with "
            "joint deltas",
        ),
        Method(
            name="bc-ee",
            label="BC-EE (end-to-end)",
            chooser="bc-ee",
            figures=("fig2_end_to_end",),
            description="end-to-end BC in end-effector space: one behaviour-cloned "
            "policy (end-effector pose deltas), trained on demonstrations in "
            "clutter, runs the whole episode from the initial configuration: "
            "reach and grasp, no start, planner or skill",
        ),
        Method(
            name="bc-joint",
            label="BC-joint (end-to-end)",
            chooser="bc-joint",
            figures=("fig2_end_to_end",),
            description="end-to-end BC in joint space: the same, the policy "
            "acting with joint deltas",
        ),
        Method(
            name="affordance",
            label="ours (perceived geometry)",
            chooser="affordance",
            ours=True,
            description="ours: the start-configuration program maximises the "
            "affordance score from the sampler's starts; planned in the perceived "
            "geometry",
        ),
        Method(
            name="affordance-privileged",
            label="ours (privileged geometry)",
            chooser="affordance",
            privileged_geometry=True,
            ours=True,
            description="ours, planned against the scene's own meshes (as the "
            "seed's simulation did)",
        ),
    )
}

# Methods of issue 17 not built yet: name -> what they need.
NOT_BUILT = {
    "ablations": "the affordance ablations need their variants' checkpoints "
    "(docs/affordance.md); none is trained yet",
}


# What the baselines lack to run place, by chooser: the place pipeline runs the
# naive and affordance choosers only (pipeline.PLACE_CHOOSERS); every baseline
# model is trained on grasp data so far (docs/baselines.md).
PLACE_MISSING = {
    "cvae": "a place CVAE (trained on place rollouts; none recorded yet) and the "
    "place pipeline's cvae chooser",
    "bc2-ee": "a place BC2-EE policy (trained on BC2 demonstrations of place "
    "starts; none recorded yet) and the place pipeline's BC2 episode",
    "bc2-joint": "a place BC2-joint policy (trained on BC2 demonstrations of place "
    "starts; none recorded yet) and the place pipeline's BC2 episode",
    "bc-ee": "end-to-end place demonstrations (w2s demos --task e2e-place is "
    "refused so far), a BC-EE policy trained on them and the place pipeline's "
    "end-to-end episode",
    "bc-joint": "end-to-end place demonstrations (w2s demos --task e2e-place is "
    "refused so far), a BC-joint policy trained on them and the place pipeline's "
    "end-to-end episode",
}


def check_task(names: list[str], task: str) -> None:
    """Refuses, in one line, the methods of ``names`` that cannot run ``task`` yet,
    naming what each lacks.

    Raises:
        ValueError: one or more of the methods cannot run ``task``.
    """
    missing = [(n, get_method(n).missing_for(task)) for n in names]
    missing = [(n, why) for n, why in missing if why]
    if missing:
        raise ValueError(
            f"--task {task}: "
            + "; ".join(
                f"method {n!r} cannot run {task} yet: needs {w}" for n, w in missing
            )
            + f" (methods that run {task}: "
            + ", ".join(n for n, m in METHODS.items() if not m.missing_for(task))
            + ")"
        )


def get_method(name: str) -> Method:
    """The registered method ``name``.

    Raises:
        ValueError: one line: not built yet (and why), or unknown.
    """
    if name in METHODS:
        return METHODS[name]
    if name in NOT_BUILT:
        raise ValueError(f"method {name!r}: {NOT_BUILT[name]}")
    raise ValueError(f"unknown method {name!r}; known: {', '.join(METHODS)}")


def parse_methods(text: str) -> list[str]:
    """ "naive,affordance" -> checked method names, in the given order, once each."""
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise ValueError("--methods: name at least one method")
    for name in names:
        get_method(name)
    return list(dict.fromkeys(names))
