"""AffordanceScorer alone (FixValue, Eval): the model's score, the scene encoded once
per observation, a new observation re-encoded; AffordanceModel loads a checkpoint."""

import numpy as np
import pytest
import torch
from test_training import TINY, samples

from w2s_drake.affordance.affordance_model import AffordanceModel, probability
from w2s_drake.affordance.network import AffordanceNetwork
from w2s_drake.affordance.scorer import AffordanceScorer
from w2s_drake.affordance.training import AffordanceTrainConfig, train_affordance
from w2s_drake.robot import panda
from w2s_drake.skills.scene_observation import SceneObservation


def observation(rng, shift=0.0):
    return SceneObservation(
        target_W=(rng.normal(size=(40, 3)) * 0.02 + [0.5, shift, 0.05]).astype(
            np.float32
        ),
        obstacles_W=(rng.normal(size=(50, 3)) * 0.05 + [0.6, 0, 0.1]).astype(
            np.float32
        ),
        q_views=np.zeros((1, 7)),
        target_raw_count=40,
        obstacle_raw_count=50,
    )


@pytest.fixture(scope="module")
def model():
    torch.manual_seed(0)
    return AffordanceModel(network=AffordanceNetwork(TINY))


class Counting(AffordanceModel):
    """The model, counting its scene encodings."""

    def __init__(self, inner):
        self.__dict__.update(inner.__dict__)
        self.encodings = 0

    def encode(self, target_W, obstacles_W):
        self.encodings += 1
        return super().encode(target_W, obstacles_W)


def test_the_scorer_scores_q_and_encodes_each_observation_once(model):
    counting = Counting(model)
    scorer = AffordanceScorer(counting)
    context = scorer.CreateDefaultContext()
    rng = np.random.default_rng(0)
    obs = observation(rng)
    scorer.GetInputPort("scene_observation").FixValue(context, obs)
    q_port = scorer.GetInputPort("panda_q")
    encoding = model.encode(obs.target_W, obs.obstacles_W)
    scores = []
    for dq in (0.0, 0.2, 0.4):
        q_port.FixValue(context, panda.Q_HOME + dq)
        logit = scorer.GetOutputPort("logit").Eval(context)[0]
        score = scorer.GetOutputPort("score").Eval(context)[0]
        expected = model.logits(encoding, (panda.Q_HOME + dq)[None])[0]
        assert logit == pytest.approx(float(expected), abs=1e-5)
        assert score == pytest.approx(float(probability(logit)))
        scores.append(score)
    assert counting.encodings == 1 and len(set(scores)) == 3
    scorer.GetInputPort("scene_observation").FixValue(context, observation(rng, 0.2))
    scorer.GetOutputPort("score").Eval(context)
    assert counting.encodings == 2


def test_gradients_come_with_the_logits(model):
    rng = np.random.default_rng(1)
    obs = observation(rng)
    enc = model.encode(obs.target_W, obs.obstacles_W)
    Q = np.stack([panda.Q_HOME, panda.Q_HOME + 0.1])
    logits, grads = model.logits_and_gradients(enc, Q)
    assert grads.shape == (2, 7) and np.allclose(
        logits, model.logits(enc, Q), atol=1e-5
    )
    assert np.abs(grads).max() > 0


def test_a_checkpoint_loads_as_the_model_it_was(tmp_path):
    config = AffordanceTrainConfig(network=TINY, epochs=1, num_threads=1)
    data = samples(4, 3)
    train_affordance(config, tmp_path, samples=data, val_samples=data, progress=False)
    loaded = AffordanceModel(tmp_path)
    assert loaded.task == "grasp" and loaded.config == config
    rng = np.random.default_rng(2)
    obs = observation(rng)
    enc = loaded.encode(obs.target_W, obs.obstacles_W)
    assert np.isfinite(loaded.logits(enc, panda.Q_HOME[None])).all()
