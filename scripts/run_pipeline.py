"""One deployed episode from a scenario file, filmed offscreen: the scene observed,
the start chosen, the reach planned and followed, the unchanged skill run, all in
the one pipeline diagram.

Run: ``python scripts/run_pipeline.py [diagrams/pipeline_grasp.yaml [out.mp4]]``
"""

import json
import sys
from pathlib import Path

import w2s_drake as w2s

ROOT = Path(__file__).resolve().parents[1]


def main(scenario_file: str, video: str) -> None:
    # 1. The scenario (Drake's yaml_load_typed) and its scene.
    scenario = w2s.load_scenario(scenario_file)
    scene = w2s.scenario_scene(scenario)

    # 2. The episode, filmed by the station's offscreen scene camera.
    result = w2s.run_pipeline_episode(
        scene=scene,
        config=scenario.pipeline,
        seed=scenario.episode_seed,
        video_path=video,
    )

    # 3. The outcome, the chosen start and where the time went.
    summary = result.to_json()
    summary.pop("optimiser")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    args = sys.argv[1:]
    main(
        args[0] if args else str(ROOT / "diagrams/pipeline_grasp.yaml"),
        args[1] if len(args) > 1 else "out/pipeline.mp4",
    )
