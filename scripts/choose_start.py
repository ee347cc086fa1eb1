"""Choose where to start the grasp skill in a generated cluttered scene: observe it,
draw three starts, and let the start-configuration program maximise the shipped
affordance model's score from them (no simulation).

Run: ``python scripts/choose_start.py [ENV_TYPE [SEED]]``
"""

import sys

import numpy as np

import w2s_drake as w2s

SKILL = w2s.MODELS_DIR / "skills" / "grasp_cpu"
AFFORDANCE = w2s.MODELS_DIR / "affordance" / "grasp_cpu"


def main(env_type: int = 3, seed: int = 0) -> None:
    # 1. A scene the oracle can complete (test objects), and the shipped models.
    scene = w2s.generate_scene(
        env_type=env_type,
        seed=seed,
        config=w2s.GeneratorConfig(split="test"),
        oracle=True,
    )
    model = w2s.AffordanceModel(AFFORDANCE)

    # 2. Observe the scene (three wrist views) and encode it once.
    sampler = w2s.StartSampler(scene=scene, domain=w2s.StartDomain.load(SKILL))
    observation = w2s.observe_scene(sampler.view, seed=seed)
    encoding = model.encode(observation.target_W, observation.obstacles_W)

    # 3. Three starts from the sampler, then the program from all three at once.
    starts, report = sampler.sample(np.random.default_rng(seed), 3)
    print("sampler:", report.summary())
    result = w2s.SolveStartConfiguration(
        view=sampler.view, model=model, encoding=encoding, initial=[s.q for s in starts]
    )

    # 4. What each start became, and the one chosen (and how much of the target
    # its wrist camera sees, occlusion included).
    for k, s in enumerate(result.starts):
        print(f"start {k}: score {s['score']:.3f}, feasible {s['feasible']}")
    print(
        f"{result.solver} ({result.status}), {result.cost_evaluations} cost "
        f"evaluations, {result.time_s:.2f} s"
    )
    if result.success:
        seen = w2s.target_visibility(sampler.view, result.q)
        print(f"chosen: score {result.score:.3f}, q = {np.round(result.q, 3)}")
        print(f"the wrist camera sees {seen.pixels} target pixels from it")
    else:
        print("no start:", result.reason)


if __name__ == "__main__":
    main(*map(int, sys.argv[1:3]))
