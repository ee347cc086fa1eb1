"""The scene observation: fused noisy clouds on the right objects, seeded, and a clear
error when no view sees the target."""

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from w2s_drake.scenes import spec as sp
from w2s_drake.skills.kinematic_view import KinematicView
from w2s_drake.skills.scene_observation import (
    ObservationConfig,
    TargetNotVisibleError,
    observe_scene,
)

TARGET_P, TARGET_SIZE = np.array([0.55, 0.0, 0.06]), np.array([0.05, 0.05, 0.12])
CAN_P, CAN_R, CAN_H = np.array([0.5, 0.2, 0.075]), 0.04, 0.15


def obj(name, shape, p, **kw):
    return sp.SceneObject(
        name=name, shape=shape, X_WO=Transform(RigidTransform(list(p))), **kw
    )


def scene(structure=()):
    return sp.SceneSpec(
        env_type=1,
        task="grasp",
        target=obj("target", sp.Box(size=list(TARGET_SIZE)), TARGET_P),
        obstacles=[obj("can", sp.Cylinder(radius=CAN_R, length=CAN_H), CAN_P)],
        structure=list(structure),
    )


@pytest.fixture(scope="module")
def view():
    return KinematicView(scene=scene(), margin_m=0.02)


def test_the_fused_clouds_lie_on_the_target_and_the_obstacle(view):
    obs = observe_scene(view, seed=0)
    assert obs.target_W.shape == (512, 3) and obs.target_W.dtype == np.float32
    assert obs.obstacles_W.shape == (1024, 3)
    assert len(obs.q_views) == 3 and obs.target_raw_count > 100
    # Within the objects' bounds, with room for the depth and extrinsic noise. Label
    # flips at the silhouette put some points on the background behind it, and FPS
    # favours such far points: most, not all, lie on the object.
    tol = 0.015
    on_target = np.all(np.abs(obs.target_W - TARGET_P) <= TARGET_SIZE / 2 + tol, 1)
    radial = np.linalg.norm(obs.obstacles_W[:, :2] - CAN_P[:2], axis=1)
    on_can = (radial <= CAN_R + tol) & (
        np.abs(obs.obstacles_W[:, 2] - CAN_P[2]) <= CAN_H / 2 + tol
    )
    assert on_target.mean() > 0.75 and on_can.mean() > 0.75
    assert np.allclose(np.median(obs.target_W, axis=0), TARGET_P, atol=0.02)
    # Every view keeps the margin and sees the target.
    for q in obs.q_views:
        assert view.collision_free(q) and view.target_pixels(q) > 0


def test_the_same_seed_observes_the_same_clouds(view):
    a, b = observe_scene(view, seed=4), observe_scene(view, seed=4)
    np.testing.assert_array_equal(a.target_W, b.target_W)
    np.testing.assert_array_equal(a.obstacles_W, b.obstacles_W)
    c = observe_scene(view, seed=5)
    assert not np.array_equal(a.target_W, c.target_W)


def test_a_target_no_view_can_see_is_reported():
    # A closed fixed box around the target hides it from every view.
    shell = [
        obj(f"wall{i}", sp.Box(size=size), p, fixed=True)
        for i, (size, p) in enumerate(
            [
                ([0.16, 0.01, 0.2], TARGET_P + [0, 0.08, 0.04]),
                ([0.16, 0.01, 0.2], TARGET_P + [0, -0.08, 0.04]),
                ([0.01, 0.15, 0.2], TARGET_P + [0.08, 0, 0.04]),
                ([0.01, 0.15, 0.2], TARGET_P + [-0.08, 0, 0.04]),
                ([0.17, 0.17, 0.01], TARGET_P + [0, 0, 0.145]),
            ]
        )
    ]
    hidden = KinematicView(scene=scene(shell), margin_m=0.02)
    config = ObservationConfig(views=2, retries=2)
    with pytest.raises(TargetNotVisibleError, match="2 views x 2 tries"):
        observe_scene(hidden, seed=0, config=config)


def test_bad_observation_settings_are_refused():
    with pytest.raises(ValueError, match="distance_m"):
        ObservationConfig(distance_m=3.0)
    with pytest.raises(ValueError, match="views"):
        ObservationConfig(views=0)
