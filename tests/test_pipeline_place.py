"""The place pipeline: observe, choose, reach and place with the held object in
the hand from the first frame on (robot geometry in the sampler's, the optimiser's
and the planner's collision checks), the naive and the affordance chooser (a tiny
untrained model); bad input is a one-line error before any scene is checked."""

import numpy as np
import pytest
import torch
from w2s_test_affordance import SMALL
from w2s_test_geometry import held_env_distance
from w2s_test_place import held_box, place_scene, tiny_place_skill

from w2s_drake.affordance.affordance_model import AffordanceModel
from w2s_drake.affordance.network import AffordanceNetwork
from w2s_drake.optimisation.start_configuration import StartOptimiserConfig
from w2s_drake.pipeline import PipelineConfig, run_pipeline_episode
from w2s_drake.planning.collision_checker import HandAttachment


@pytest.fixture(scope="module")
def place_skill(tmp_path_factory):
    return tiny_place_skill(tmp_path_factory.mktemp("place_skill"))


def test_the_place_pipeline_refuses_bad_input_in_one_line(place_skill, capsys):
    from w2s_drake.cli.main import main

    with pytest.raises(ValueError, match="naive and affordance choosers only"):
        run_pipeline_episode(
            scene=place_scene(),
            config=PipelineConfig(task="place", chooser="cvae"),
            held=held_box(),
        )
    grasp_model = AffordanceModel(network=AffordanceNetwork(SMALL))
    grasp_model.task = "grasp"
    with pytest.raises(ValueError, match="affordance model is for grasp"):
        run_pipeline_episode(
            scene=place_scene(),
            config=PipelineConfig(
                task="place", chooser="affordance", skill=str(place_skill)
            ),
            model=grasp_model,
            held=held_box(),
        )
    cases = [
        (["--method", "naive", "--skill", "models/skills/grasp_cpu"], "not place"),
        ([], "no affordance checkpoint at models/affordance/place_cpu"),
        # Refused before its (place) checkpoint is looked for.
        (["--method", "cvae"], "method 'cvae' cannot run place yet: needs a place"),
    ]
    for extra, message in cases:
        assert main(["run", "--task", "place", *extra]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and message in err, err


@pytest.mark.slow
@pytest.mark.parametrize("chooser", ["naive", "affordance"])
def test_a_place_episode_runs_end_to_end_holding_the_object(chooser, place_skill):
    torch.manual_seed(0)
    model = AffordanceModel(network=AffordanceNetwork(SMALL))
    scene, held = place_scene(), held_box()
    config = PipelineConfig(
        task="place",
        chooser=chooser,
        skill=str(place_skill),
        optimiser=StartOptimiserConfig(max_iterations=20),
    )
    result = run_pipeline_episode(
        scene=scene, config=config, seed=0, model=model, held=held
    )
    assert result.stage in ("", "skill"), result.failure_reason
    assert result.success or result.failure_reason
    # The start keeps the margin with the held object in the hand (Drake's signed
    # distances on the true scene), and the reach came first.
    attached = HandAttachment(name="target", X_EO=held.X_EO, width=held.width)
    assert held_env_distance(scene, np.array(result.q_start), attached) >= 0.01
    assert result.handover_s > 0 and result.sim_s > result.handover_s
    assert result.steps > 0 and result.plan["success"]
    if chooser == "affordance":
        assert result.optimiser["cost_evaluations"] > 0
        assert np.isfinite(result.logit) and 0 < result.score < 1
    else:
        assert np.isnan(result.score) and result.optimiser is None


def test_the_place_scenario_loads_as_typed_data():
    from w2s_drake import MODELS_DIR
    from w2s_drake.pipeline import load_scenario

    scenario = load_scenario(MODELS_DIR.parent / "diagrams" / "pipeline_place.yaml")
    assert scenario.pipeline.task == "place" and scenario.pipeline.chooser == "naive"
    assert scenario.pipeline.skill == "models/skills/place_cpu"
