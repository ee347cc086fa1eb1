"""The affordance network: keypoints equal Drake's, d logit / d q is autograd's and
matches finite differences, a batch scores as its rows do, every variant runs."""

import numpy as np
import pytest
import torch
from pydrake.multibody.plant import MultibodyPlant

from w2s_drake.affordance.kinematics import PandaKeypoints
from w2s_drake.affordance.network import (
    AffordanceNetwork,
    affordance_preset,
    empty_obstacles,
)
from w2s_drake.learning.pointnet2 import SamplingIndices, compute_sampling
from w2s_drake.learning.policy_network import count_parameters
from w2s_drake.robot import panda

torch.set_num_threads(1)
VARIANTS = [
    {},
    {"graph": "homogeneous"},
    {"edge_features": False},
    {"graph": "none"},
    {"conv": "gcn"},
]


def drake_keypoints(q: np.ndarray) -> np.ndarray:
    plant = MultibodyPlant(0.0)
    model = panda.AddPanda(plant=plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    full = plant.GetPositions(context)
    full[panda.arm_joint_indices(plant, model.instance)] = q
    plant.SetPositions(context, full)
    out = []
    for name in panda.KEYPOINT_LINKS:
        body = plant.GetBodyByName(name, model.instance)
        out.append(body.EvalPoseInWorld(context) @ body.default_com())
    return np.array(out)


def test_keypoints_are_the_model_files_link_centres_of_mass():
    keypoints = PandaKeypoints().double()
    rng = np.random.default_rng(0)
    Q = rng.uniform(panda.Q_LOWER, panda.Q_UPPER, size=(5, 7))
    got = keypoints(torch.as_tensor(Q)).numpy()
    for q, kp in zip(Q, got, strict=True):
        np.testing.assert_allclose(kp, drake_keypoints(q), atol=1e-6)
    with pytest.raises(ValueError, match=r"\(B, 7\)"):
        keypoints(torch.zeros(7, dtype=torch.float64))


def scene_inputs(config, rng, obstacles=True):
    target = rng.normal(size=(config.target_points, 3)) * 0.03 + [0.55, 0, 0.06]
    if obstacles:
        obst = rng.normal(size=(config.obstacle_points, 3)) * 0.1 + [0.5, 0.15, 0.1]
    else:
        obst = empty_obstacles(config.obstacle_points)
    target, obst = target.astype(np.float32), obst.astype(np.float32)

    def sampling(points, sa1, sa2):
        s = compute_sampling(points, sa1, sa2)
        return SamplingIndices(*(torch.as_tensor(x)[None] for x in s.fields()))

    return (
        torch.as_tensor(target)[None],
        torch.as_tensor(obst)[None],
        sampling(target, config.target_sa1, config.target_sa2),
        sampling(obst, config.obstacle_sa1, config.obstacle_sa2),
    )


@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: str(v or "main"))
def test_gradient_in_q_matches_finite_differences(variant):
    torch.manual_seed(0)
    config = affordance_preset("cpu", **variant)
    net = AffordanceNetwork(config).double()
    rng = np.random.default_rng(1)
    t, o, st, so = scene_inputs(config, rng)
    enc = net.encode_scene(t.double(), o.double(), st, so).detach()
    q = torch.tensor(
        (panda.Q_HOME + 0.1)[None], dtype=torch.float64, requires_grad=True
    )
    index = torch.zeros(1, dtype=torch.long)
    net.score(enc, q, index).sum().backward()
    grad = q.grad[0].numpy()
    eps = 1e-6
    fd = []
    with torch.no_grad():
        for i in range(7):
            dq = torch.zeros(1, 7, dtype=torch.float64)
            dq[0, i] = eps
            up = net.score(enc, q + dq, index)
            down = net.score(enc, q - dq, index)
            fd.append(float((up - down) / (2 * eps)))
    np.testing.assert_allclose(grad, fd, rtol=1e-4, atol=1e-7)
    assert np.abs(grad).max() > 0  # the score depends on q


@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: str(v or "main"))
def test_a_batch_scores_as_its_rows_do_across_scenes(variant):
    torch.manual_seed(0)
    config = affordance_preset("cpu", **variant)
    net = AffordanceNetwork(config).eval()
    rng = np.random.default_rng(2)
    a, b = scene_inputs(config, rng), scene_inputs(config, rng, obstacles=False)
    enc = net.encode_scene(
        torch.cat([a[0], b[0]]),
        torch.cat([a[1], b[1]]),
        *[
            SamplingIndices(
                *(
                    torch.cat([x, y])
                    for x, y in zip(sa.fields(), sb.fields(), strict=True)
                )
            )
            for sa, sb in ((a[2], b[2]), (a[3], b[3]))
        ],
    )
    Q = torch.as_tensor(
        rng.uniform(panda.Q_LOWER, panda.Q_UPPER, (5, 7)), dtype=torch.float32
    )
    index = torch.tensor([0, 1, 0, 1, 1])
    with torch.no_grad():
        batch = net.score(enc, Q, index)
        rows = torch.cat(
            [net.score(enc, Q[i : i + 1], index[i : i + 1]) for i in range(5)]
        )
    assert batch.shape == (5,) and torch.isfinite(batch).all()
    torch.testing.assert_close(batch, rows, atol=1e-5, rtol=1e-5)


def test_presets_sizes_and_bad_configs():
    cpu = count_parameters(AffordanceNetwork(affordance_preset("cpu")))
    paper = count_parameters(AffordanceNetwork(affordance_preset("paper")))
    assert cpu < 0.5e6 and 2.5e6 < paper < 4e6
    assert affordance_preset("cpu", conv="gcn").variant() == "hetero-gcn-noedge"
    assert affordance_preset("cpu", graph="none").variant() == "no-graph"
    with pytest.raises(ValueError, match="graph"):
        affordance_preset("cpu", graph="star")
    with pytest.raises(ValueError, match="unknown preset"):
        affordance_preset("gpu")


@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: str(v or "main"))
def test_the_dense_evaluation_is_pygs_message_passing(variant):
    torch.manual_seed(3)
    config = affordance_preset("cpu", **variant)
    net = AffordanceNetwork(config).double().eval()
    rng = np.random.default_rng(4)
    t, o, st, so = scene_inputs(config, rng)
    enc = net.encode_scene(t.double(), o.double(), st, so).detach()
    Q = torch.as_tensor(rng.uniform(panda.Q_LOWER, panda.Q_UPPER, (4, 7)))
    Q.requires_grad_(True)
    index = torch.zeros(4, dtype=torch.long)
    dense = net.score(enc, Q, index, dense=True)
    (g_dense,) = torch.autograd.grad(dense.sum(), Q)
    sparse = net.score(enc, Q, index, dense=False)
    (g_sparse,) = torch.autograd.grad(sparse.sum(), Q)
    torch.testing.assert_close(dense, sparse, atol=1e-10, rtol=1e-9)
    torch.testing.assert_close(g_dense, g_sparse, atol=1e-10, rtol=1e-9)


def test_eval_mode_caches_the_q_independent_parts_with_the_same_result():
    torch.manual_seed(5)
    config = affordance_preset("cpu")
    net = AffordanceNetwork(config).double()
    rng = np.random.default_rng(6)
    t, o, st, so = scene_inputs(config, rng)
    enc = net.encode_scene(t.double(), o.double(), st, so).detach()
    Q = torch.as_tensor(rng.uniform(panda.Q_LOWER, panda.Q_UPPER, (3, 7)))
    index = torch.zeros(3, dtype=torch.long)
    grads = []
    for mode in ("train", "eval", "eval"):
        net.train(mode == "train")
        q = Q.clone().requires_grad_(True)
        logits = net.score(enc, q, index)
        (g,) = torch.autograd.grad(logits.sum(), q)
        grads.append((logits.detach(), g))
        assert len(enc.cache) == (0 if mode == "train" else 1)
    for logits, g in grads[1:]:
        torch.testing.assert_close(logits, grads[0][0], atol=1e-12, rtol=1e-10)
        torch.testing.assert_close(g, grads[0][1], atol=1e-12, rtol=1e-10)
