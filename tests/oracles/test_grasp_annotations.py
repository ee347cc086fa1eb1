"""Antipodal grasp sampling on meshes."""

import numpy as np
import pytest
import trimesh

from w2s_drake.oracles.grasp_annotations import (
    GraspSamplerConfig,
    hand_hits_points,
    load_or_sample_grasps,
    sample_antipodal_grasps,
)


def test_box_grasps_are_antipodal_across_its_narrow_sides():
    box = trimesh.creation.box([0.05, 0.12, 0.2])
    config = GraspSamplerConfig(candidates=300, max_grasps=40)
    grasps = sample_antipodal_grasps(box, rng=np.random.default_rng(0), config=config)
    assert len(grasps) >= 10
    for g in grasps:
        X = g.pose()
        # Only the 5 cm side fits the hand (<= 7.2 cm); the line between the contacts
        # is along the box's x, and the frame is a rotation.
        assert g.width == pytest.approx(0.05, abs=1e-6)
        assert abs(X[:3, 1] @ [1, 0, 0]) > np.cos(np.deg2rad(15))
        np.testing.assert_allclose(X[:3, :3].T @ X[:3, :3], np.eye(3), atol=1e-9)


def test_too_wide_objects_get_no_grasps_and_sampling_is_seeded():
    big = trimesh.creation.box([0.1, 0.1, 0.1])
    assert (
        sample_antipodal_grasps(
            big, rng=np.random.default_rng(0), config=GraspSamplerConfig(candidates=200)
        )
        == []
    )
    cyl = trimesh.creation.cylinder(radius=0.025, height=0.12, sections=32)
    a = sample_antipodal_grasps(
        cyl, rng=np.random.default_rng(3), config=GraspSamplerConfig(candidates=200)
    )
    b = sample_antipodal_grasps(
        cyl, rng=np.random.default_rng(3), config=GraspSamplerConfig(candidates=200)
    )
    assert a == b and len(a) > 0


def test_hand_box_test_sees_points_inside_the_fingers():
    # A point at the left finger's pad centre, at opening 0.05.
    assert hand_hits_points(np.array([[0.0, 0.034, -0.018]]), 0.05)
    assert not hand_hits_points(np.array([[0.0, 0.0, -0.018]]), 0.05)
    # Swept: a point behind the palm is hit only when sweeping from 8 cm back.
    p = np.array([[0.0, 0.034, -0.12]])
    assert not hand_hits_points(p, 0.05) and hand_hits_points(p, 0.05, sweep=0.08)


def test_annotations_are_cached(tmp_path):
    cyl = trimesh.creation.cylinder(radius=0.025, height=0.12, sections=32)
    config = GraspSamplerConfig(candidates=150)
    a = load_or_sample_grasps(
        mesh=cyl, source="cyl/0/0", cache_root=tmp_path, config=config
    )
    files = list((tmp_path / "grasps").glob("*.json"))
    assert len(files) == 1
    b = load_or_sample_grasps(
        mesh=None, source="cyl/0/0", cache_root=tmp_path, config=config
    )
    assert a == b
