"""The generative baseline: the CVAE's shapes and limits, its training (the loss
falls, seeded runs and a resumed run end on the same weights, the checkpoint
round-trips, the affordance model's SA weights load), and the chooser's starts pass
the start sampler's checks in a small scene."""

import dataclasses as dc

import numpy as np
import pytest
import torch
from pydrake.common.yaml import yaml_dump_typed
from w2s_test_affordance import SMALL, obj
from w2s_test_geometry import robot_env_distance

from w2s_drake.affordance.network import AffordanceNetwork, _sa
from w2s_drake.affordance.training import (
    AffordanceTrainConfig,
    collate_scenes,
    scene_inputs,
)
from w2s_drake.baselines.cvae import CVAEConfig, StartCVAE, load_sa_weights
from w2s_drake.baselines.cvae_chooser import CVAEChooserConfig, choose_cvae_starts
from w2s_drake.baselines.cvae_model import CVAEModel
from w2s_drake.baselines.cvae_training import (
    CVAETrainConfig,
    StartSceneSample,
    train_cvae,
)
from w2s_drake.cli.main import main
from w2s_drake.fileio import load_yaml_typed
from w2s_drake.learning import checkpoint as ckpt
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.start_sampler import NoStartError, StartDomain, StartSampler

# The SA layers of the tiny affordance config (SMALL), so its weights load.
TINY = CVAEConfig(
    preset="custom",
    target_points=SMALL.target_points,
    obstacle_points=SMALL.obstacle_points,
    target_sa1=SMALL.target_sa1,
    target_sa2=SMALL.target_sa2,
    obstacle_sa1=SMALL.obstacle_sa1,
    obstacle_sa2=SMALL.obstacle_sa2,
    scene_width=16,
    hidden=32,
    latent=2,
)
CONFIG = CVAETrainConfig(
    network=TINY, epochs=4, batch_scenes=2, sa_init="", num_threads=1
)


def scene_sample(rng, key: str, q: np.ndarray, p_WT=None) -> StartSceneSample:
    p_WT = rng.uniform([0.4, -0.2, 0.05], [0.7, 0.2, 0.1]) if p_WT is None else p_WT
    target = p_WT + rng.normal(0, 0.02, (300, 3))
    obstacles = rng.uniform([0.3, -0.4, 0.0], [0.8, 0.4, 0.3], (600, 3))
    t, o, ts, os_ = scene_inputs(target, obstacles, TINY)
    return StartSceneSample(key, 2, t, o, ts, os_, np.asarray(q, np.float32))


def synthetic(n_scenes: int, seed: int) -> list[StartSceneSample]:
    """Scenes whose successful starts cluster around a q that moves with the
    target's y (so the condition matters)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n_scenes):
        p = rng.uniform([0.4, -0.2, 0.05], [0.7, 0.2, 0.1])
        centre = panda.Q_HOME + np.r_[3 * p[1], np.zeros(6)]
        q = centre + rng.normal(0, 0.05, (3, 7))
        out.append(scene_sample(rng, f"s{i}", q, p))
    return out


@pytest.fixture(scope="module")
def data():
    return synthetic(6, 0), synthetic(3, 1)


def _weights(path):
    from safetensors.torch import load_file

    return load_file(str(path))


def _same(a, b) -> bool:
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_shapes_limits_and_the_loss_terms(data):
    torch.manual_seed(0)
    net = StartCVAE(TINY)
    batch = collate_scenes(data[0][:2])
    c = net.encode_scene(
        batch["target"],
        batch["obstacles"],
        batch["target_sampling"],
        batch["obstacle_sampling"],
    )
    assert c.shape == (2, TINY.condition_width)
    loss = net.loss(c, batch["q"], batch["scene"], beta=0.5)
    B = len(batch["q"])
    assert loss.total.shape == loss.nll.shape == loss.kl.shape == (B,)
    assert torch.allclose(loss.total, loss.nll + 0.5 * loss.kl)
    assert bool((loss.kl >= -1e-6).all())
    # Decoded starts lie inside the limits shrunk by the margin, even from far z.
    q = net.sample(c, torch.tensor([0, 1] * 50)).detach().numpy()
    m = TINY.limit_margin_rad
    assert q.shape == (100, 7)
    assert (q > panda.Q_LOWER + m - 1e-5).all() and (q < panda.Q_UPPER - m + 1e-5).all()
    z = torch.full((4, TINY.latent), 50.0)
    u = net.decode(z, c[[0, 0, 1, 1]])
    assert bool((u.abs() <= 1).all())
    # The standard prior is N(0, I); the prior network depends on the scene.
    standard = StartCVAE(dc.replace(TINY, prior="standard"))
    mu, lv = standard.prior(c)
    assert not mu.any() and not lv.any() and standard.prior_net is None
    mu, _ = net.prior(c)
    assert not torch.allclose(mu[0], mu[1])


def test_bad_configs_are_refused_in_one_line():
    with pytest.raises(ValueError, match="prior: 'flat'"):
        CVAEConfig(prior="flat")
    with pytest.raises(ValueError, match="limit_margin_rad"):
        CVAEConfig(limit_margin_rad=2.0)
    with pytest.raises(ValueError, match="sa2.centres <= sa1.centres"):
        CVAEConfig(target_points=8)
    with pytest.raises(ValueError, match="beta"):
        CVAETrainConfig(beta=-1.0)
    # The config round-trips through Drake's YAML.
    text = yaml_dump_typed(CONFIG)
    assert load_yaml_typed(CVAETrainConfig, text=text) == CONFIG


def test_the_loss_falls_and_validation_is_reported(tmp_path, data):
    train, val = data
    config = dc.replace(CONFIG, epochs=40, lr=3e-3, batch_scenes=3)
    metrics = train_cvae(
        config, tmp_path / "c", progress=False, samples=train, val_samples=val
    )
    history = metrics["history"]
    assert history[-1]["train_loss"] < history[0]["train_loss"] - 2.0
    assert history[-1]["val_nelbo"] < history[0]["val_nelbo"]
    for key in ("val_coverage_rad", "val_coverage_median_rad", "val_kl"):
        assert np.isfinite(history[-1][key])
    assert metrics["train_starts"] == 18 and metrics["val_starts"] == 9
    assert metrics["marginal_coverage_rad"] > 0
    assert (tmp_path / "c" / ckpt.CURVES).is_file()
    best = metrics["best"]
    assert best["key"] == "val_nelbo"
    assert best["value"] == min(h["val_nelbo"] for h in history)


def test_seeded_runs_and_a_resumed_run_end_on_the_same_weights(tmp_path, data):
    train, val = data
    kw = dict(progress=False, samples=train, val_samples=val)
    config = dc.replace(CONFIG, epochs=4)
    train_cvae(config, tmp_path / "a", **kw)
    train_cvae(config, tmp_path / "b", **kw)
    train_cvae(dc.replace(config, epochs=2), tmp_path / "r", **kw)
    train_cvae(config, tmp_path / "r", resume=True, **kw)
    a = _weights(tmp_path / "a" / ckpt.WEIGHTS)
    assert _same(a, _weights(tmp_path / "b" / ckpt.WEIGHTS))
    assert _same(a, _weights(tmp_path / "r" / ckpt.WEIGHTS))
    # The frozen SA stacks did not move; the rest did.
    torch.manual_seed(CONFIG.seed)
    fresh = StartCVAE(TINY).state_dict()
    assert all(torch.equal(a[k], fresh[k]) for k in a if "_sa." in k)
    assert not torch.equal(a["decoder.0.weight"], fresh["decoder.0.weight"])
    with pytest.raises(ValueError, match="pass --resume"):
        train_cvae(config, tmp_path / "a", **kw)
    with pytest.raises(ValueError, match="differs from this run's"):
        train_cvae(dc.replace(config, beta=0.5), tmp_path / "a", resume=True, **kw)


def test_the_checkpoint_round_trips_and_samples_seeded(tmp_path, data):
    train, val = data
    out = tmp_path / "c"
    train_cvae(CONFIG, out, progress=False, samples=train, val_samples=val)
    model = CVAEModel(out)
    assert model.task == "grasp"
    net = StartCVAE(TINY)
    ckpt.load_weights(out / ckpt.BEST_WEIGHTS, net)
    assert _same(net.state_dict(), model.network.state_dict())
    s = val[0]
    c = model.condition(s.target, s.obstacles)
    assert c.shape == (1, TINY.condition_width)
    a = model.sample(c, 5, np.random.default_rng(3))
    b = model.sample(c, 5, np.random.default_rng(3))
    assert a.shape == (5, 7) and np.array_equal(a, b)
    nelbo = model.nelbo(c, a, np.random.default_rng(0))
    assert nelbo.shape == (5,) and np.isfinite(nelbo).all()
    (out / ckpt.BEST_WEIGHTS).write_bytes(b"torn")
    with pytest.raises(ckpt.CheckpointError, match="best_weights"):
        CVAEModel(out)


def test_the_affordance_models_sa_weights_load(tmp_path):
    torch.manual_seed(1)
    affordance = AffordanceNetwork(SMALL)
    ckpt.save_config(tmp_path, AffordanceTrainConfig(network=SMALL))
    ckpt.save_weights(tmp_path / ckpt.BEST_WEIGHTS, affordance, {})
    torch.manual_seed(2)
    net = StartCVAE(TINY)
    load_sa_weights(net, tmp_path)
    theirs = affordance.state_dict()
    ours = net.state_dict()
    sa = [k for k in ours if k.startswith(("target_sa.", "obstacle_sa."))]
    assert sa and all(torch.equal(ours[k], theirs[k]) for k in sa)
    other = dc.replace(TINY, target_sa2=_sa(8, 0.08, 8, [16, 16]))
    with pytest.raises(ValueError, match="differ from the CVAE's in target_sa2"):
        load_sa_weights(StartCVAE(other), tmp_path)


def test_the_cli_refuses_bad_input_in_one_line(tmp_path, capsys):
    code = main(
        [
            "train-baseline",
            "--method",
            "cvae",
            "--task",
            "grasp",
            "--data",
            str(tmp_path / "missing"),
            "--out",
            str(tmp_path / "out"),
            "--sa-init",
            "",
        ]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "missing" in err, err


# --- the chooser --------------------------------------------------------------------
DOMAIN = StartDomain(task="grasp", distance_m=[0.15, 0.30], view_angle_rad=0.25)


@pytest.fixture(scope="module")
def scene_and_sampler():
    target = obj("target", sp.Box(size=[0.05, 0.05, 0.12]), [0.55, 0.0, 0.06])
    obstacles = [
        obj("left", sp.Box(size=[0.06, 0.06, 0.16]), [0.55, 0.14, 0.08]),
        obj("behind", sp.Box(size=[0.06, 0.2, 0.2]), [0.70, 0.0, 0.1]),
    ]
    scene = sp.SceneSpec(env_type=2, task="grasp", target=target, obstacles=obstacles)
    return scene, StartSampler(scene=scene, domain=DOMAIN)


def test_the_chooser_keeps_starts_that_pass_the_samplers_checks(
    tmp_path, scene_and_sampler
):
    scene, sampler = scene_and_sampler
    starts, _ = sampler.sample(np.random.default_rng(0), 4)
    # A CVAE fitted to this scene's sampled starts (clouds: points on the objects).
    rng = np.random.default_rng(0)
    sample = scene_sample(
        rng, "scene", [s.q for s in starts], np.array([0.55, 0, 0.06])
    )
    config = dc.replace(CONFIG, epochs=150, lr=3e-3)
    train_cvae(config, tmp_path / "c", progress=False, samples=[sample], val_samples=[])
    model = CVAEModel(tmp_path / "c")
    choice = choose_cvae_starts(
        model=model,
        sampler=sampler,
        target_W=sample.target,
        obstacles_W=sample.obstacles,
        keep=3,
        rng=np.random.default_rng(1),
        config=CVAEChooserConfig(samples=16),
    )
    assert 1 <= len(choice.starts) <= 3
    nelbos = [n for _, n in choice.starts]
    assert nelbos == sorted(nelbos)
    for q, _ in choice.starts:
        reason, checked = sampler.check(q)
        assert reason == "" and checked.target_pixels >= 40
        assert robot_env_distance(scene, q) >= 0.015
    assert "CVAE starts kept" in choice.summary()
    # A configuration inside an obstacle is rejected with the sampler's reason.
    q_in = np.array([0.25, 0.6, 0.0, -1.6, 0.0, 2.2, 0.8])
    reason, none = sampler.check(q_in)
    assert none is None and reason
    # A scene where no sample can pass: NoStartError counting the reasons.
    strict = StartSampler(
        scene=scene,
        domain=DOMAIN,
        config=dc.replace(sampler.config, min_target_pixels=20_000),
    )
    with pytest.raises(NoStartError, match="no CVAE start .*rejected: target occluded"):
        choose_cvae_starts(
            model=model,
            sampler=strict,
            target_W=sample.target,
            obstacles_W=sample.obstacles,
            keep=3,
            rng=np.random.default_rng(1),
            config=CVAEChooserConfig(samples=8),
        )
