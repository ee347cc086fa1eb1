"""The start optimisation: the start it returns keeps the margin (Drake's own
distances), looks at and sees the target, scores at least as well as where it
started; a scene with no feasible start is reported as such."""

import numpy as np
import pytest
import torch
from w2s_test_affordance import SMALL, obj
from w2s_test_geometry import robot_env_distance

from w2s_drake.affordance.affordance_model import AffordanceModel
from w2s_drake.affordance.network import AffordanceNetwork
from w2s_drake.optimisation.start_configuration import (
    SolveStartConfiguration,
    StartOptimiserConfig,
    best_starts,
)
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.scene_observation import observe_scene
from w2s_drake.skills.start_sampler import StartDomain, StartSampler

DOMAIN = StartDomain(task="grasp", distance_m=[0.15, 0.3], view_angle_rad=0.25)


def scene(structure=()):
    return sp.SceneSpec(
        env_type=2,
        task="grasp",
        target=obj("target", sp.Box(size=[0.05, 0.05, 0.12]), [0.55, 0, 0.06]),
        obstacles=[
            obj("can", sp.Cylinder(radius=0.04, length=0.15), [0.5, 0.17, 0.075]),
            obj("box", sp.Box(size=[0.06, 0.06, 0.2]), [0.62, -0.12, 0.1]),
        ],
        structure=list(structure),
    )


@pytest.fixture(scope="module")
def model():
    torch.manual_seed(0)
    return AffordanceModel(network=AffordanceNetwork(SMALL))


def observed_scene(model):
    """The test scene, its start sampler, and its observation's encoding."""
    s = scene()
    sampler = StartSampler(scene=s, domain=DOMAIN)
    observation = observe_scene(sampler.view, seed=0)
    return s, sampler, model.encode(observation.target_W, observation.obstacles_W)


def test_the_chosen_start_is_clear_looks_at_the_target_and_scores_higher(model):
    s, sampler, encoding = observed_scene(model)
    starts, _ = sampler.sample(np.random.default_rng(0), 3)
    config = StartOptimiserConfig(max_iterations=30)
    result = SolveStartConfiguration(
        view=sampler.view,
        model=model,
        encoding=encoding,
        initial=[x.q for x in starts],
        config=config,
    )
    assert result.success, result.reason
    assert len(result.starts) == 3 and result.cost_evaluations > 0
    assert robot_env_distance(s, result.q) >= config.margin_m - 2e-3
    _, angle = sampler.view.view_of_target(result.q)
    assert angle <= config.gaze_cone_rad + 1e-3
    assert sampler.view.target_pixels(result.q) > 0
    initial_best = max(model.logits(encoding, np.array([x.q for x in starts])))
    assert result.logit >= initial_best - 1e-4
    assert result.logit == max(x["logit"] for x in result.starts if x["feasible"])
    assert set(result.to_json()) >= {"q", "score", "starts", "status", "time_s"}
    assert 0 < result.cpu_s < 10 * result.time_s + 1


def test_a_scene_without_a_feasible_start_is_reported(model):
    # The target shut in a fixed box: no configuration sees it.
    p = np.array([0.55, 0, 0.06])
    shell = [
        obj(f"wall{i}", sp.Box(size=size), p + offset, fixed=True)
        for i, (size, offset) in enumerate(
            [
                ([0.16, 0.01, 0.2], [0, 0.08, 0.04]),
                ([0.16, 0.01, 0.2], [0, -0.08, 0.04]),
                ([0.01, 0.15, 0.2], [0.08, 0, 0.04]),
                ([0.01, 0.15, 0.2], [-0.08, 0, 0.04]),
                ([0.17, 0.17, 0.01], [0, 0, 0.145]),
            ]
        )
    ]
    closed = scene(shell)
    open_sampler = StartSampler(scene=scene(), domain=DOMAIN)
    starts, _ = open_sampler.sample(np.random.default_rng(1), 2)
    view = StartSampler(scene=closed, domain=DOMAIN).view
    rng = np.random.default_rng(2)
    target = (rng.normal(size=(64, 3)) * 0.02 + p).astype(np.float32)
    encoding = model.encode(target, np.zeros((0, 3), np.float32))
    result = SolveStartConfiguration(
        view=view,
        model=model,
        encoding=encoding,
        initial=[x.q for x in starts],
        config=StartOptimiserConfig(max_iterations=10),
    )
    assert not result.success and result.q is None
    assert "no start satisfies the constraints" in result.reason
    assert not any(x["feasible"] for x in result.starts)


def test_a_copy_that_ends_infeasible_keeps_its_feasible_initial_start(model):
    s, sampler, encoding = observed_scene(model)
    starts, _ = sampler.sample(np.random.default_rng(3), 3)
    # One major iteration: SNOPT stops long before the copies are feasible again.
    result = SolveStartConfiguration(
        view=sampler.view,
        model=model,
        encoding=encoding,
        initial=[x.q for x in starts],
        config=StartOptimiserConfig(max_iterations=1),
    )
    kept = [c for c in result.starts if c["kept"] == "q0"]
    for c in kept:
        np.testing.assert_array_equal(c["q"], c["q0"])
    # The sampler's starts are feasible here, so every copy ends with a usable
    # start (its solution or its initial start) no lower than where it began.
    assert result.success and all(c["feasible"] for c in result.starts)
    assert {c["kept"] for c in result.starts} <= {"solution", "q0"}
    q0_logits = model.logits(encoding, np.array([x.q for x in starts]))
    for c, q0_logit in zip(result.starts, q0_logits, strict=True):
        assert c["logit"] >= q0_logit - 1e-5
    assert result.logit >= max(q0_logits) - 1e-5


def test_best_starts_are_the_highest_scoring_candidates_best_first(model):
    rng = np.random.default_rng(4)
    target = (rng.normal(size=(64, 3)) * 0.02 + [0.55, 0, 0.06]).astype(np.float32)
    encoding = model.encode(target, np.zeros((0, 3), np.float32))
    candidates = rng.uniform(-1, 1, size=(9, 7))
    logits = model.logits(encoding, candidates)
    best = best_starts(model, encoding, candidates, 3)
    np.testing.assert_allclose(
        model.logits(encoding, np.stack(best)), np.sort(logits)[::-1][:3], atol=1e-6
    )
    assert len(best_starts(model, encoding, candidates[:2], 3)) == 2
    with pytest.raises(ValueError, match="candidates"):
        best_starts(model, encoding, candidates[:, :6], 3)
    with pytest.raises(ValueError, match="n: must be >= 1"):
        best_starts(model, encoding, candidates, 0)


def test_a_solve_from_the_best_of_more_draws_is_clear_and_sees_the_target(model):
    s, sampler, encoding = observed_scene(model)
    draws, _ = sampler.sample(np.random.default_rng(5), 8)
    candidates = np.stack([x.q for x in draws])
    config = StartOptimiserConfig(max_iterations=10)
    result = SolveStartConfiguration(
        view=sampler.view,
        model=model,
        encoding=encoding,
        initial=best_starts(model, encoding, candidates, 3),
        config=config,
    )
    assert result.success, result.reason
    assert robot_env_distance(s, result.q) >= config.margin_m - 2e-3
    _, angle = sampler.view.view_of_target(result.q)
    assert angle <= config.gaze_cone_rad + 1e-3
    assert sampler.view.target_pixels(result.q) > 0
    # Never below the best of all the draws (it is one of the initial starts).
    assert result.logit >= model.logits(encoding, candidates).max() - 1e-5
