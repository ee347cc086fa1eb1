"""What a deployed episode depends on (PipelineConfig), a deployed episode as data
(PipelineScenario, the files in diagrams/) and what it gives (PipelineResult); the
pipeline's choosers and stages (w2s_drake/pipeline/__init__.py tells the story)."""

# No ``from __future__ import annotations``: Drake's YAML reader needs real types.
import dataclasses as dc
from pathlib import Path

from w2s_drake import shipped_path
from w2s_drake.baselines.cvae_chooser import CVAEChooserConfig
from w2s_drake.optimisation.start_configuration import StartOptimiserConfig
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.perceived_scene import PerceivedSceneConfig
from w2s_drake.skills.scene_observation import ObservationConfig
from w2s_drake.skills.start_sampler import StartSamplerConfig

CHOOSERS = (
    "affordance",
    "naive",
    "cvae",
    "bc2-ee",
    "bc2-joint",
    "bc-ee",
    "bc-joint",
)
# The choosers that are a BC2 policy (reach and hand-over learnt), not a start.
BC2_CHOOSERS = ("bc2-ee", "bc2-joint")
# The choosers that are an end-to-end policy (the whole episode learnt).
E2E_CHOOSERS = ("bc-ee", "bc-joint")
# The learnt policies the policy choosers run: chooser -> (the PipelineConfig
# field naming its checkpoint, the checkpoint's role, its action space).
POLICY_CHECKPOINTS = {
    "bc2-ee": ("bc2_ee", "bc2", "ee"),
    "bc2-joint": ("bc2_joint", "bc2", "joint"),
    "bc-ee": ("bc_ee", "e2e", "ee"),
    "bc-joint": ("bc_joint", "e2e", "joint"),
}
# The choosers the place pipeline runs (the baselines' checkpoints and episodes
# are grasp's so far; evaluation/methods.PLACE_MISSING says what each lacks).
PLACE_CHOOSERS = ("naive", "affordance")
# The stages a result names, in order.
STAGES = ("observe", "know", "choose", "reach", "skill")


def shipped_models(task: str) -> dict[str, str]:
    """The checkpoint directory of each learnt model for ``task``, by PipelineConfig
    field, where the repo ships them (models/; PipelineConfig's defaults are
    grasp's). A directory may not exist yet: no place affordance model or baseline
    is shipped so far."""
    return {
        "skill": f"models/skills/{task}_cpu",
        "affordance": f"models/affordance/{task}_cpu",
        "cvae": f"models/baselines/cvae_{task}_cpu",
        "bc2_ee": f"models/baselines/bc2_ee_{task}_cpu",
        "bc2_joint": f"models/baselines/bc2_joint_{task}_cpu",
        "bc_ee": f"models/baselines/bc_ee_{task}_cpu",
        "bc_joint": f"models/baselines/bc_joint_{task}_cpu",
    }


@dc.dataclass
class PipelineConfig:
    """Everything one deployed episode depends on besides the scene and seed."""

    task: str = "grasp"
    # The skill's checkpoint directory (it holds start_domain.json).
    skill: str = "models/skills/grasp_cpu"
    # The affordance model's checkpoint directory (chooser "affordance").
    affordance: str = "models/affordance/grasp_cpu"
    # The generative baseline's CVAE checkpoint directory (chooser "cvae").
    cvae: str = "models/baselines/cvae_grasp_cpu"
    # The BC2 baselines' policy checkpoints (choosers "bc2-ee", "bc2-joint"), and
    # the steps at 30 Hz their policy has to signal the hand-over.
    bc2_ee: str = "models/baselines/bc2_ee_grasp_cpu"
    bc2_joint: str = "models/baselines/bc2_joint_grasp_cpu"
    bc2_max_steps: int = 300
    # The end-to-end baselines' policy checkpoints (choosers "bc-ee", "bc-joint"),
    # and the steps at 30 Hz their policy has to close the gripper (the BC2
    # reach's 300 plus the skill's 240).
    bc_ee: str = "models/baselines/bc_ee_grasp_cpu"
    bc_joint: str = "models/baselines/bc_joint_grasp_cpu"
    e2e_max_steps: int = 540
    # "affordance" (the method), "naive" (the sampler's start), "cvae" (the
    # generative baseline's samples), "bc2-ee" / "bc2-joint" (a BC2 policy),
    # "bc-ee" / "bc-joint" (an end-to-end policy).
    chooser: str = "affordance"
    # Starts drawn by the sampler: the optimiser's initial guesses.
    starts: int = 3
    # The sampler draws this many (0: ``starts``; else at least ``starts``) and the
    # optimiser starts from the best ``starts`` of them by the model's score (one
    # batched call); the naive baseline keeps the first ``starts`` draws as they are.
    start_draws: int = 0
    # Plan against the scene's own meshes instead of the perceived geometry.
    privileged_geometry: bool = False
    # The arm's configuration when the episode begins, rad.
    q_initial: list[float] = dc.field(default_factory=lambda: list(panda.Q_HOME))
    # The skill's gripper logit offset (None: the checkpoint's gripper.json).
    gripper_logit_offset: float | None = None
    observation: ObservationConfig = dc.field(default_factory=ObservationConfig)
    perceived: PerceivedSceneConfig = dc.field(default_factory=PerceivedSceneConfig)
    sampler: StartSamplerConfig = dc.field(default_factory=StartSamplerConfig)
    optimiser: StartOptimiserConfig = dc.field(default_factory=StartOptimiserConfig)
    cvae_chooser: CVAEChooserConfig = dc.field(default_factory=CVAEChooserConfig)
    planner: PlannerConfig = dc.field(default_factory=PlannerConfig)

    def __post_init__(self):
        if self.task not in sp.TASKS:
            raise ValueError(f"PipelineConfig.task: {self.task!r} not in {sp.TASKS}")
        if self.chooser not in CHOOSERS:
            raise ValueError(
                f"PipelineConfig.chooser: {self.chooser!r} not in {CHOOSERS}"
            )
        if self.start_draws and self.start_draws < self.starts:
            raise ValueError(
                f"PipelineConfig.start_draws: must be 0 (as many as starts) or "
                f">= starts ({self.starts}), got {self.start_draws}"
            )
        for name in ("bc2_max_steps", "e2e_max_steps", "starts"):
            if getattr(self, name) < 1:
                raise ValueError(
                    f"PipelineConfig.{name}: must be >= 1, got {getattr(self, name)}"
                )
        if len(self.q_initial) != 7:
            raise ValueError("PipelineConfig.q_initial: need 7 joint angles (rad)")

    @classmethod
    def for_task(cls, task: str, **fields) -> "PipelineConfig":
        """A config for ``task`` with its shipped models' directories
        (shipped_models); ``fields`` set any field, those paths included."""
        if task not in sp.TASKS:
            raise ValueError(f"PipelineConfig.task: {task!r} not in {sp.TASKS}")
        return cls(task=task, **{**shipped_models(task), **fields})

    def with_shipped_paths(self) -> "PipelineConfig":
        """A copy whose checkpoint paths are found from any working directory
        (w2s_drake.shipped_path: a relative path not found here is the repo's)."""
        names = ("skill", "affordance", "cvae", "bc2_ee", "bc2_joint", "bc_ee")
        names += ("bc_joint",)
        return dc.replace(self, **{n: shipped_path(getattr(self, n)) for n in names})


@dc.dataclass
class PipelineScenario:
    """A deployed episode as data (the files in diagrams/, read with Drake's
    ``yaml_load_typed`` through ``load_scenario``)."""

    # A scene file (YAML, as `w2s scene` writes); empty: generate one.
    scene_file: str = ""
    # The generated scene: env type (1-6), seed and object split; the generator
    # keeps it only where the oracle completes the task (shared/paper/ §3).
    env_type: int = 3
    seed: int = 0
    split: str = "test"
    # Your own target mesh in the generated scene (empty: a library object).
    target_mesh: str = ""
    # The episode's seed (observation, sampler, planner, sensor noise).
    episode_seed: int = 0
    pipeline: PipelineConfig = dc.field(default_factory=PipelineConfig)


def load_scenario(path: str | Path) -> PipelineScenario:
    """A PipelineScenario from a YAML file; a one-line ValueError naming the bad
    field otherwise."""
    from w2s_drake.fileio import load_yaml_typed

    return load_yaml_typed(PipelineScenario, path=path)


def scenario_scene(scenario: PipelineScenario) -> sp.SceneSpec:
    """The scenario's scene: its file, or generated and oracle-validated."""
    from w2s_drake.oracles.grasp_episode import grasp_oracle_completes
    from w2s_drake.scenes.generator import GeneratorConfig, generate_scene
    from w2s_drake.scenes.scene_file import load_scene

    if scenario.scene_file:
        if scenario.target_mesh:
            raise ValueError("a scenario has a scene_file or a target_mesh, not both")
        return load_scene(Path(scenario.scene_file).expanduser())
    if scenario.pipeline.task != "grasp":
        raise ValueError("a place scenario's scene: scenario_place_scene")
    return generate_scene(
        env_type=scenario.env_type,
        seed=scenario.seed,
        task=scenario.pipeline.task,
        config=GeneratorConfig(split=scenario.split, target_mesh=scenario.target_mesh),
        oracle=grasp_oracle_completes,
    )


def scenario_place_scene(scenario: PipelineScenario):
    """A place scenario's scene and its held object in the hand (HeldInHand): its
    file, with the grasp the place oracle's check completes it with, or generated
    and kept only where that check completes it (generate_place_scene).

    Raises:
        ValueError: the scenario is not for place, names a target mesh (the
            generated place scene's held object is a library object), or the check
            does not complete its scene file.
    """
    from w2s_drake.oracles.place_scene_check import (
        generate_place_scene,
        place_oracle_start,
    )
    from w2s_drake.scenes.generator import GeneratorConfig
    from w2s_drake.scenes.scene_file import load_scene

    if scenario.pipeline.task != "place":
        raise ValueError(f"scenario_place_scene: task {scenario.pipeline.task!r}")
    if scenario.target_mesh:
        raise ValueError("--target-mesh: the place pipeline holds a library object")
    if scenario.scene_file:
        scene = load_scene(Path(scenario.scene_file).expanduser())
        start = place_oracle_start(scene)
        if not start:
            raise ValueError(
                f"{scenario.scene_file}: the place oracle's check does not complete "
                f"it ({start.verdict.reason})"
            )
        return scene, start.held
    return generate_place_scene(
        env_type=scenario.env_type,
        seed=scenario.seed,
        config=GeneratorConfig(split=scenario.split),
    )


@dc.dataclass
class PipelineResult:
    """One deployed episode: the outcome, the chosen start and where time went."""

    success: bool
    collision: bool
    # "" on success; else why, and the stage it happened in (one of STAGES).
    failure_reason: str
    stage: str
    # The start reached (7, rad), its score and logit from the affordance model
    # (NaN for the naive and cvae choosers), its negative ELBO under the CVAE
    # (chooser "cvae", nats; NaN otherwise), and which candidate it was (0: the
    # best).
    q_start: list[float] | None = None
    score: float = float("nan")
    logit: float = float("nan")
    nelbo: float = float("nan")
    candidate: int = -1
    # The model's score of the configuration the arm reached, read in the diagram
    # at the hand-over (AffordanceScorer; NaN without a model).
    reached_score: float = float("nan")
    # The optimiser's result (StartResult.to_json) and the plan's summary.
    optimiser: dict | None = None
    plan: dict | None = None
    # Sampler's report, observation's pixel counts, perceived boxes.
    sampling: str = ""
    observed_target_points: int = 0
    perceived_boxes: int = 0
    # Skill steps at 30 Hz, simulated seconds (reach included) and when the skill
    # took over, s; a BC2 policy's steps before its hand-over (-1: it never did);
    # an end-to-end policy's steps are all ``steps`` (no hand-over: 0, 0.0).
    steps: int = 0
    reach_steps: int = 0
    sim_s: float = 0.0
    handover_s: float = 0.0
    # Wall time per stage, s (STAGES, plus "build" of the simulation diagram).
    wall_s: dict = dc.field(default_factory=dict)
    video: str = ""

    def to_json(self) -> dict:
        return dc.asdict(self)
