"""The start sampler: every accepted start keeps the margin (checked against Drake's own
signed distances), sees the target (occlusion included), lies in the widened domain;
seeded; a scene without a start says why; the domain is measured from demos."""

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform
from w2s_test_geometry import robot_env_distance

from w2s_drake.datasets.episode import EpisodeRecord, EpisodeSpec
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.start_pose import X_TcpCamera
from w2s_drake.skills.start_sampler import (
    NoStartError,
    StartDomain,
    StartSampler,
    StartSamplerConfig,
)

DOMAIN = StartDomain(task="grasp", distance_m=[0.15, 0.30], view_angle_rad=0.25)
MARGIN = 0.02


def box(name, p, size, **kw):
    return sp.SceneObject(
        name=name,
        shape=sp.Box(size=size),
        X_WO=Transform(RigidTransform([p[0], p[1], p[2]])),
        **kw,
    )


def grasp_scene(target_xy=(0.55, 0.0), obstacles=()):
    return sp.SceneSpec(
        env_type=2,
        task="grasp",
        target=box("target", (*target_xy, 0.06), [0.05, 0.05, 0.12]),
        obstacles=list(obstacles),
    )


@pytest.fixture(scope="module")
def cluttered():
    obstacles = [
        box("left", (0.55, 0.14, 0.08), [0.06, 0.06, 0.16]),
        box("behind", (0.70, 0.0, 0.1), [0.06, 0.2, 0.2]),
    ]
    scene = grasp_scene(obstacles=obstacles)
    sampler = StartSampler(scene=scene, domain=DOMAIN)
    starts, report = sampler.sample(np.random.default_rng(0), 6)
    return scene, sampler, starts, report


def test_accepted_starts_keep_the_margin_and_see_the_target(cluttered):
    scene, sampler, starts, report = cluttered
    assert len(starts) == 6 and report.accepted == 6
    assert report.tries >= 6 and 0 < report.acceptance_rate <= 1
    assert sum(report.rejections.values()) == report.tries - report.accepted
    lo, hi = DOMAIN.distance_m
    for start in starts:
        # Drake's own distances, outside the sampler's checker.
        assert robot_env_distance(scene, start.q) >= MARGIN - 1e-3
        assert start.target_pixels >= StartSamplerConfig().min_target_pixels
        assert start.target_pixels == sampler.view.target_pixels(start.q)
        # Within the domain widened by `beyond` (0.5).
        assert lo - 0.075 - 1e-9 <= start.distance_m <= hi + 0.075 + 1e-9
        assert start.view_angle_rad <= 1.5 * DOMAIN.view_angle_rad + 1e-9
        assert sampler.view.view_of_target(start.q) == pytest.approx(
            (start.distance_m, start.view_angle_rad)
        )


def test_the_same_seed_draws_the_same_starts(cluttered):
    scene, sampler, starts, _ = cluttered
    again, _ = sampler.sample(np.random.default_rng(0), 6)
    assert all(np.array_equal(a.q, b.q) for a, b in zip(starts, again, strict=True))
    other, _ = sampler.sample(np.random.default_rng(1), 1)
    assert not np.array_equal(other[0].q, starts[0].q)


def test_an_object_between_camera_and_target_hides_it(cluttered):
    scene, sampler, starts, _ = cluttered
    q = starts[0].q
    p_WC = sampler.view.X_WCamera(q).translation()
    p_WT = sampler.view.p_WT
    # A 6 cm cube halfway along the line of sight.
    mid = p_WC + 0.5 * (p_WT - p_WC)
    blocker = box("blocker", mid, [0.06, 0.06, 0.06], fixed=True)
    hidden = StartSampler(
        scene=grasp_scene(obstacles=[*scene.obstacles, blocker]), domain=DOMAIN
    )
    assert hidden.view.target_pixels(q) < 0.5 * starts[0].target_pixels


def test_camera_away_negatives_do_not_see_the_target(cluttered):
    _, sampler, _, _ = cluttered
    away, _ = sampler.sample(np.random.default_rng(2), 3, looking_away=True)
    for start in away:
        assert start.looking_away and start.target_pixels == 0
        assert sampler.view.target_pixels(start.q) == 0


def test_a_scene_with_no_start_says_why():
    far = grasp_scene(target_xy=(1.6, 0.0))
    sampler = StartSampler(
        scene=far, domain=DOMAIN, config=StartSamplerConfig(max_tries_per_start=4)
    )
    with pytest.raises(NoStartError, match=r"0/2 starts from 8 tries.*unreachable"):
        sampler.sample(np.random.default_rng(0), 2)


def test_bad_arguments_are_refused():
    place_domain = StartDomain(task="place", distance_m=[0.2, 0.3], view_angle_rad=0.2)
    with pytest.raises(ValueError, match="for the place skill, the scene for grasp"):
        StartSampler(scene=grasp_scene(), domain=place_domain)
    with pytest.raises(ValueError, match="distance_m"):
        StartDomain(task="grasp", distance_m=[0.3, 0.1], view_angle_rad=0.2)
    with pytest.raises(ValueError, match="margin_m"):
        StartSamplerConfig(margin_m=-0.01)


def _record(p_CT: np.ndarray, index: int) -> EpisodeRecord:
    """A one-step demo whose target cloud centre is p_CT in the camera frame."""
    p_ET = X_TcpCamera @ p_CT
    cloud = (p_ET + 0.002 * np.array([[1, 0, 0], [-1, 0, 0]])).astype(np.float32)
    return EpisodeRecord(
        spec=EpisodeSpec(task="grasp", index=index, seed=index),
        scene_yaml="",
        object_source="box/0/0",
        success=True,
        collision=False,
        failure_reason="",
        target_cloud_E=cloud[None],
        target_raw_count=np.array([40], np.int32),
        X_WE=np.eye(4)[None],
        actions=np.eye(4)[None],
        gripper=np.zeros(1, np.uint8),
        q=np.zeros((1, 7)),
    )


def test_the_domain_is_measured_from_demos_and_round_trips(tmp_path):
    # Targets straight ahead at 10..30 cm, and one 0.3 rad off the axis at 20 cm.
    records = [_record(np.array([0, 0, d]), i) for i, d in enumerate((0.1, 0.2, 0.3))]
    off = 0.2 * np.array([np.sin(0.3), 0.0, np.cos(0.3)])
    records.append(_record(off, 3))
    domain = StartDomain.from_records(records, source="synthetic")
    assert domain.episodes == 4
    assert domain.distance_m[0] == pytest.approx(
        np.quantile([0.1, 0.2, 0.2, 0.3], 0.05)
    )
    assert domain.distance_m[1] == pytest.approx(
        np.quantile([0.1, 0.2, 0.2, 0.3], 0.95)
    )
    assert domain.view_angle_rad == pytest.approx(np.quantile([0, 0, 0, 0.3], 0.95))
    # X_WE is the identity: the camera's elevation above each target is that of
    # p_TcpCamera - p_ET in E.
    elevations = []
    for r in records:
        p_TC = X_TcpCamera.translation() - r.target_cloud_E[0].mean(axis=0)
        elevations.append(np.arcsin(p_TC[2] / np.linalg.norm(p_TC)))
    assert domain.elevation_rad == pytest.approx(
        [np.quantile(elevations, 0.05), np.quantile(elevations, 0.95)], abs=1e-6
    )
    domain.save(tmp_path / "start_domain.json")
    assert StartDomain.load(tmp_path) == domain
    with pytest.raises(FileNotFoundError, match="measure the skill's start domain"):
        StartDomain.load(tmp_path / "missing")


def test_check_judges_a_configuration_from_elsewhere_by_the_same_rules(cluttered):
    scene, sampler, starts, _ = cluttered
    reason, sample = sampler.check(starts[0].q)
    assert reason == "" and sample.target_pixels == starts[0].target_pixels
    # The same configuration against a domain it is not in: no IK ran, so the
    # reason does not say "after IK".
    far = StartSampler(
        scene=scene,
        domain=StartDomain(task="grasp", distance_m=[0.6, 0.7], view_angle_rad=0.25),
    )
    assert far.check(starts[0].q) == ("off the domain", None)
    with pytest.raises(ValueError, match="7 finite joint angles"):
        sampler.check(np.full(7, np.nan))
