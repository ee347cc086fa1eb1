import dataclasses as dc

import numpy as np
import pytest
import torch
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from w2s_drake.learning.pointnet2 import (
    SamplingIndices,
    SetAbstractionConfig,
    _gather,
    ball_query,
    compute_sampling,
    fps_indices,
)
from w2s_drake.learning.policy_network import (
    PolicyNetwork,
    PolicyNetworkConfig,
    count_parameters,
    policy_preset,
)

torch.set_num_threads(1)

TINY = PolicyNetworkConfig(
    preset="custom",
    num_points=32,
    sa1=SetAbstractionConfig(16, 0.05, 8, [8, 8]),
    sa2=SetAbstractionConfig(4, 0.1, 4, [16]),
    global_widths=[32],
    hidden=16,
)


def _cloud(rng, n=32):
    return (rng.normal(size=(n, 3)) * 0.04 + [0, 0, 0.2]).astype(np.float32)


def _batched_sampling(clouds: np.ndarray, config=TINY) -> SamplingIndices:
    """Sampling of (B, L, N, 3) clouds, with leading axes (B, L)."""
    B, L = clouds.shape[:2]
    per = [
        compute_sampling(c, config.sa1, config.sa2)
        for c in clouds.reshape(B * L, -1, 3)
    ]
    return SamplingIndices(
        *(
            torch.from_numpy(np.stack([getattr(s, f) for s in per])).reshape(
                B, L, *getattr(per[0], f).shape
            )
            for f in SamplingIndices.FIELDS
        )
    )


def test_fps_indices():
    rng = np.random.default_rng(0)
    pts = _cloud(rng, 100)
    idx = fps_indices(pts, 10)
    assert idx.shape == (10,) and len(set(idx.tolist())) == 10
    assert np.array_equal(idx, fps_indices(pts, 10))  # a function of the points
    # Exact FPS: each pick is the point farthest from those picked before it.
    for i in range(1, 10):
        d = np.linalg.norm(pts[:, None] - pts[idx[:i]][None], axis=2).min(axis=1)
        assert d[idx[i]] == pytest.approx(d.max())
    # Fewer points than asked: all of them, then repeats.
    assert fps_indices(pts[:3], 7).tolist() == [0, 1, 2, 0, 1, 2, 0]


def test_ball_query_first_in_radius_and_padding():
    pts = np.array([[0, 0, 0], [0.5, 0, 0], [0.01, 0, 0], [0.02, 0, 0]], np.float32)
    groups = ball_query(pts, pts[:2], radius=0.015, k=3)
    # Centre 0: points 0 and 2 are in range (index order), padded with the first.
    assert groups[0].tolist() == [0, 2, 0]
    # Centre 1 has only itself.
    assert groups[1].tolist() == [1, 1, 1]
    assert ball_query(pts, pts[:1], 1.0, 6).shape == (1, 6)


def test_compute_sampling_shapes_and_ranges():
    s = compute_sampling(_cloud(np.random.default_rng(1)), TINY.sa1, TINY.sa2)
    assert s.centres1.shape == (16,) and s.groups1.shape == (16, 8)
    assert s.centres2.shape == (4,) and s.groups2.shape == (4, 8 // 2)
    assert s.groups1.max() < 32 and s.centres2.max() < 16 and s.groups2.max() < 16


def test_forward_shapes():
    rng = np.random.default_rng(2)
    clouds = np.stack([[_cloud(rng) for _ in range(3)] for _ in range(2)])
    net = PolicyNetwork(TINY)
    out, (h, c) = net(
        torch.from_numpy(clouds),
        torch.zeros(2, 3, dtype=torch.bool),
        _batched_sampling(clouds),
    )
    assert out["translation"].shape == (2, 3, 3)
    assert out["rotation_6d"].shape == (2, 3, 6)
    assert out["gripper_logit"].shape == (2, 3)
    assert h.shape == c.shape == (2, 16)


def test_sequence_equals_steps_with_carried_state():
    rng = np.random.default_rng(3)
    clouds = np.stack([[_cloud(rng) for _ in range(4)]])
    sampling = _batched_sampling(clouds)
    empty = torch.tensor([[False, True, False, False]])
    net = PolicyNetwork(TINY)
    with torch.no_grad():
        whole, _ = net(torch.from_numpy(clouds), empty, sampling)
        state, logits = None, []
        for t in range(4):
            step = SamplingIndices(*(x[:, t : t + 1] for x in sampling.fields()))
            out, state = net(
                torch.from_numpy(clouds[:, t : t + 1]), empty[:, t : t + 1], step, state
            )
            logits.append(out["gripper_logit"])
    assert torch.allclose(torch.cat(logits, dim=1), whole["gripper_logit"], atol=1e-6)


def test_valid_mask_skips_padding_without_changing_valid_steps():
    rng = np.random.default_rng(4)
    clouds = np.stack([[_cloud(rng) for _ in range(3)] for _ in range(2)])
    sampling = _batched_sampling(clouds)
    empty = torch.tensor([[False, False, True], [True, False, False]])
    valid = torch.tensor([[True, True, True], [True, True, False]])
    net = PolicyNetwork(TINY)
    with torch.no_grad():
        full, _ = net(torch.from_numpy(clouds), empty, sampling)
        masked, _ = net(torch.from_numpy(clouds), empty, sampling, valid=valid)
    for key in full:
        assert torch.allclose(full[key][valid], masked[key][valid], atol=1e-6)


def test_empty_steps_ignore_the_points():
    rng = np.random.default_rng(5)
    a = np.stack([[_cloud(rng)]])
    b = np.zeros_like(a)
    empty = torch.ones(1, 1, dtype=torch.bool)
    net = PolicyNetwork(TINY)
    with torch.no_grad():
        out_a, _ = net(torch.from_numpy(a), empty, _batched_sampling(a))
        out_b, _ = net(torch.from_numpy(b), empty, _batched_sampling(b))
    assert torch.equal(out_a["translation"], out_b["translation"])


def test_set_abstraction_matches_the_grouped_mlp():
    """The layer's per-point first layer is the same function as the textbook MLP on
    grouped [features, offset / r]."""
    rng = np.random.default_rng(6)
    clouds = np.stack([[_cloud(rng)]])
    sampling = _batched_sampling(clouds)
    net = PolicyNetwork(TINY)
    sa = net.encoder.sa1
    pos = torch.from_numpy(clouds[:, 0]) / TINY.position_scale_m
    c, g = sampling.centres1[:, 0], sampling.groups1[:, 0]
    with torch.no_grad():
        got, _ = sa(None, pos, c, g)
        offsets = (_gather(pos, g) - _gather(pos, c).unsqueeze(2)) / sa.radius
        want = sa.rest(torch.relu(sa.first(offsets))).amax(dim=2)
    assert torch.allclose(got, want, atol=1e-5)


def test_preset_parameter_counts():
    paper = count_parameters(PolicyNetwork(policy_preset("paper")))
    cpu = count_parameters(PolicyNetwork(policy_preset("cpu")))
    assert 1.8e6 < paper < 2.2e6  # the paper's ~2M
    assert cpu < paper / 3
    assert policy_preset("paper").feature_dim == policy_preset("cpu").feature_dim == 512
    assert policy_preset("paper").hidden == 128
    assert policy_preset("paper").num_points == 1024


def test_config_validation_names_the_bad_value():
    with pytest.raises(ValueError, match="sa1.centres 300 > num_points 256"):
        dc.replace(policy_preset("cpu"), sa1=SetAbstractionConfig(300, 0.03, 16, [8]))
    with pytest.raises(ValueError, match="radius_m"):
        SetAbstractionConfig(8, -1.0, 4, [8])
    with pytest.raises(ValueError, match="unknown preset"):
        policy_preset("gpu")


def test_config_yaml_round_trip():
    for config in (policy_preset("cpu"), policy_preset("paper"), TINY):
        text = yaml_dump_typed(config)
        assert yaml_load_typed(schema=PolicyNetworkConfig, data=text) == config
