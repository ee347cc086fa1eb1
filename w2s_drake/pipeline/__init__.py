"""The deployed pipeline (shared/paper/ §2.3): observe the scene, choose where to
start the unchanged skill, reach that start without collision, run the skill.

``run_pipeline_episode(scene=..., config=..., seed=...)`` reads top to bottom, one
step per stage:

1. **observe**: the wrist camera's views of the target fused into target and
   obstacle clouds (skills/scene_observation.py, the same procedure as the
   affordance rollouts), in the true scene;
2. **know**: the geometry the robot plans against, by default the perceived scene
   built from those clouds (skills/perceived_scene.py), or with
   ``privileged_geometry`` the scene's own meshes, as the seed's simulation did;
3. **choose**: ``starts`` starts from the start sampler in that geometry, then, for
   the method (``chooser="affordance"``), the start-configuration program
   (optimisation/start_configuration.py) maximises the affordance model's score from
   them; the naive baseline (``chooser="naive"``) takes the sampler's starts as they
   are; the generative baseline (``chooser="cvae"``) samples starts from its CVAE for
   the observation and keeps those that pass the sampler's checks
   (baselines/cvae_chooser.py);
   the BC2 baselines (``chooser="bc2-ee"`` / ``"bc2-joint"``) have no stages 1-4:
   their policy drives the arm from the initial configuration until it signals the
   hand-over, then the skill runs, in one diagram (``run_bc2_episode``); the
   end-to-end baselines (``chooser="bc-ee"`` / ``"bc-joint"``) have no stage but
   the last: their policy runs the whole episode (``run_e2e_episode``);
4. **reach**: the planner (planning/planner.py) from the initial configuration to
   the best start; where it cannot, the next best start is tried;
5. **skill**: one Drake diagram (station/diagrams.MakeSkillDiagram with a
   PipelineSupervisor) follows the reach, then runs the skill's SkillExecutor from
   the start, with the ContactMonitor judging the whole episode on the true
   geometry (DESIGN §5).

Every failure is an outcome with a reason (``PipelineResult.failure_reason`` and the
``stage`` it happened in), never a traceback: no visible target, no start, no
feasible optimised start, no reachable start, a collision, a dropped object.

Modules: pipeline_config.py (PipelineConfig, PipelineScenario, PipelineResult),
pipeline_episode.py (run_pipeline_episode), policy_episode.py (the policy
baselines' episodes), episode_diagram.py (the models loaded and the one diagram
every episode runs).
"""

from w2s_drake.pipeline.pipeline_config import (
    BC2_CHOOSERS,
    CHOOSERS,
    E2E_CHOOSERS,
    PLACE_CHOOSERS,
    POLICY_CHECKPOINTS,
    STAGES,
    PipelineConfig,
    PipelineResult,
    PipelineScenario,
    load_scenario,
    scenario_place_scene,
    scenario_scene,
    shipped_models,
)
from w2s_drake.pipeline.pipeline_episode import known_scene, run_pipeline_episode
from w2s_drake.pipeline.policy_episode import run_bc2_episode, run_e2e_episode

__all__ = [
    "BC2_CHOOSERS",
    "CHOOSERS",
    "E2E_CHOOSERS",
    "PLACE_CHOOSERS",
    "POLICY_CHECKPOINTS",
    "STAGES",
    "PipelineConfig",
    "PipelineResult",
    "PipelineScenario",
    "known_scene",
    "load_scenario",
    "run_bc2_episode",
    "run_e2e_episode",
    "run_pipeline_episode",
    "scenario_place_scene",
    "scenario_scene",
    "shipped_models",
]
