"""Choose where to start the grasp skill in a generated cluttered scene: observe it,
draw three starts, and let the start-configuration program maximise the shipped
affordance model's score from them (no simulation).

Run: ``python scripts/choose_start.py [ENV_TYPE [SEED]]``
"""

import sys
from pathlib import Path

import numpy as np

from w2s_drake.affordance.affordance_model import AffordanceModel
from w2s_drake.optimisation.start_configuration import SolveStartConfiguration
from w2s_drake.oracles.grasp_episode import grasp_oracle_completes
from w2s_drake.scenes.generator import GeneratorConfig, generate_scene
from w2s_drake.skills.scene_observation import observe_scene
from w2s_drake.skills.start_sampler import StartDomain, StartSampler

ROOT = Path(__file__).resolve().parents[1]


def main(env_type: int = 3, seed: int = 0) -> None:
    # 1. A scene the oracle can complete (test objects), and the shipped models.
    scene = generate_scene(
        env_type=env_type,
        seed=seed,
        config=GeneratorConfig(split="test"),
        oracle=grasp_oracle_completes,
    )
    skill = ROOT / "models/skills/grasp_cpu"
    model = AffordanceModel(ROOT / "models/affordance/grasp_cpu")

    # 2. Observe the scene (three wrist views) and encode it once.
    sampler = StartSampler(scene=scene, domain=StartDomain.load(skill))
    observation = observe_scene(sampler.view, seed=seed)
    encoding = model.encode(observation.target_W, observation.obstacles_W)

    # 3. Three starts from the sampler, then the program from all three at once.
    starts, report = sampler.sample(np.random.default_rng(seed), 3)
    print("sampler:", report.summary())
    result = SolveStartConfiguration(
        view=sampler.view, model=model, encoding=encoding, initial=[s.q for s in starts]
    )

    # 4. What each start became, and the one chosen.
    for k, s in enumerate(result.starts):
        print(f"start {k}: score {s['score']:.3f}, feasible {s['feasible']}")
    print(
        f"{result.solver} ({result.status}), {result.cost_evaluations} cost "
        f"evaluations, {result.time_s:.2f} s"
    )
    if result.success:
        print(f"chosen: score {result.score:.3f}, q = {np.round(result.q, 3)}")
    else:
        print("no start:", result.reason)


if __name__ == "__main__":
    main(*map(int, sys.argv[1:3]))
