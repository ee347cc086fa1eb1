"""The precomputed graph (the scorer's eval path) gives PyG's message passing's
logits and d logit / d q, in float32, on a tiny random network and the shipped
model, for several scenes at once and an empty obstacle cloud."""

import numpy as np
import pytest
import torch
from test_network import scene_inputs
from w2s_test_affordance import SMALL

from w2s_drake import MODELS_DIR
from w2s_drake.affordance.affordance_model import AffordanceModel
from w2s_drake.affordance.network import AffordanceNetwork, affordance_preset
from w2s_drake.affordance.precomputed_graph import PrecomputedGraph
from w2s_drake.learning.pointnet2 import SamplingIndices
from w2s_drake.robot import panda

torch.set_num_threads(1)
SHIPPED = MODELS_DIR / "affordance" / "grasp_cpu"


def two_scenes(net, rng):
    """An encoding of two scenes, the second without obstacles."""
    inputs = [scene_inputs(net.config, rng), scene_inputs(net.config, rng, False)]
    target, obstacles = (torch.cat([x[i] for x in inputs]) for i in (0, 1))
    sampling = [
        SamplingIndices(
            *(torch.cat(f) for f in zip(*(x[i].fields() for x in inputs), strict=True))
        )
        for i in (2, 3)
    ]
    with torch.no_grad():
        return net.encode_scene(target, obstacles, *sampling)


def logits_and_gradients(net, encoding, Q, index, dense):
    q = Q.clone().requires_grad_(True)
    logits = net.score(encoding, q, index, dense=dense)
    (grad,) = torch.autograd.grad(logits.sum(), q)
    return logits.detach(), grad


@pytest.mark.parametrize("which", ["tiny", "shipped"])
def test_the_precomputed_graph_is_pygs_message_passing(which):
    torch.manual_seed(0)
    if which == "tiny":
        net = AffordanceNetwork(SMALL).eval()
    else:
        net = AffordanceModel(SHIPPED).network
    rng = np.random.default_rng(1)
    encoding = two_scenes(net, rng)
    Q = torch.as_tensor(
        rng.uniform(panda.Q_LOWER, panda.Q_UPPER, (5, 7)), dtype=torch.float32
    )
    index = torch.tensor([0, 1, 0, 1, 1])
    fast = logits_and_gradients(net, encoding, Q, index, dense=True)
    assert len(encoding.cache) == 1  # the precomputed graph, built once
    again = logits_and_gradients(net, encoding, Q, index, dense=True)
    reference = logits_and_gradients(net, encoding, Q, index, dense=False)
    assert reference[1].abs().max() > 1e-3  # a gradient to compare
    for got, want in zip(fast + again, reference + reference, strict=True):
        torch.testing.assert_close(got, want, atol=1e-5, rtol=1e-5)
    # Rows scored alone score as in the batch.
    alone = net.score(encoding, Q[:1], index[:1]).detach()
    torch.testing.assert_close(alone, fast[0][:1], atol=1e-5, rtol=1e-5)


def test_only_the_hetero_gatv2_graph_with_edge_features_is_precomputed():
    config = affordance_preset("cpu", edge_features=False)
    net = AffordanceNetwork(config).eval()
    encoding = two_scenes(net, np.random.default_rng(2))
    with pytest.raises(ValueError, match="hetero GATv2 graph with edge features"):
        PrecomputedGraph(net, encoding)
    net.score(encoding, torch.zeros(2, 7), torch.tensor([0, 1]))  # its own path
