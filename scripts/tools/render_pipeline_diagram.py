"""Renders the deployed pipeline's Drake diagram (station, PipelineSupervisor,
SkillExecutor, AffordanceScorer, contact monitor, video recorder) with Graphviz.

Run: ``python scripts/tools/render_pipeline_diagram.py`` (writes
docs/images/pipeline_diagram.png and the .dot beside it; needs Graphviz's ``dot``).
"""

import argparse
import subprocess
from pathlib import Path

import torch
from pydrake.math import RigidTransform

from w2s_drake.affordance.affordance_model import AffordanceModel
from w2s_drake.affordance.network import AffordanceNetwork, AffordanceNetworkConfig
from w2s_drake.affordance.scorer import AffordanceScorer
from w2s_drake.evaluation.station_demo import StationDemoConfig, demo_scene
from w2s_drake.fileio import atomic_write_text
from w2s_drake.oracles.waypoint_oracle import OracleConfig, WaypointOracle
from w2s_drake.skills.skill_episode import SkillEpisodeRunner


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/images/pipeline_diagram.png")
    args = parser.parse_args()
    # The wiring does not depend on the weights or the policy: an untrained model
    # of the cpu preset and a one-waypoint oracle stand in.
    torch.manual_seed(0)
    model = AffordanceModel(network=AffordanceNetwork(AffordanceNetworkConfig()))
    runner = SkillEpisodeRunner(
        scene=demo_scene(StationDemoConfig()),
        policy=WaypointOracle([RigidTransform()], OracleConfig()),
        task="grasp",
        reach=True,
        scorer=AffordanceScorer(model),
        video=True,
    )
    out = Path(args.out)
    dot = out.with_suffix(".dot")
    atomic_write_text(dot, runner.diagram.GetGraphvizString(max_depth=1))
    subprocess.run(["dot", "-Tpng", "-Gdpi=80", str(dot), "-o", str(out)], check=True)
    print(f"wrote {out} and {dot}")


if __name__ == "__main__":
    main()
