"""The sphere cover's lower bound against Drake: kinematics, containment, bounds."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.geometry import Box as DrakeBox
from pydrake.geometry import Capsule

from w2s_drake.planning.hard_queries import MakeHardScene
from w2s_drake.planning.planner import MakePandaCollisionChecker
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.planning.sphere_model import CoverShape, _sdf
from w2s_drake.robot.panda import Q_HOME, Q_LOWER, Q_UPPER


@pytest.fixture(scope="module")
def cage_checker():
    scene, _ = MakeHardScene("cage", np.random.default_rng(3))
    return MakePandaCollisionChecker(
        scene=scene, config=PlannerConfig(sphere_bound=True)
    )


def _random_configs(rng, n):
    """Half uniform in the limits, half near home (bent arm, close to the scene)."""
    uniform = rng.uniform(Q_LOWER, Q_UPPER, size=(n // 2, 7))
    near = np.clip(Q_HOME + rng.normal(0.0, 0.5, (n - n // 2, 7)), Q_LOWER, Q_UPPER)
    return np.vstack([uniform, near])


def test_kinematics_match_drake(cage_checker):
    bound = cage_checker.sphere_bound
    plant = cage_checker.checker.plant()
    context = plant.CreateDefaultContext()
    Q = _random_configs(np.random.default_rng(0), 6)
    R, p = bound.kinematics.poses(Q)
    for n, q in enumerate(Q):
        plant.SetPositions(context, cage_checker.full_q(q))
        for k, body in enumerate(bound.kinematics.carriers):
            X_WB = plant.EvalBodyPoseInWorld(context, body)
            np.testing.assert_allclose(p[n, k], X_WB.translation(), atol=1e-12)
            np.testing.assert_allclose(R[n, k], X_WB.rotation().matrix(), atol=1e-12)


@pytest.mark.parametrize(
    "shape", [Capsule(0.06, 0.15), Capsule(0.025, 0.14), DrakeBox(0.06, 0.2, 0.06)]
)
def test_cover_contains_the_shape(shape):
    centres, radii = CoverShape(shape)
    rng = np.random.default_rng(1)
    if isinstance(shape, Capsule):
        # Points on the surface: the cylinder's side and the two caps.
        r, h = shape.radius(), shape.length() / 2
        theta, z = rng.uniform(0, 2 * np.pi, 4000), rng.uniform(-h, h, 4000)
        side = np.column_stack([r * np.cos(theta), r * np.sin(theta), z])
        u = rng.normal(size=(4000, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        caps = r * u
        caps[:, 2] += np.sign(u[:, 2]) * h
        points = np.vstack([side, caps])
    else:
        half = np.array([shape.width(), shape.depth(), shape.height()]) / 2
        points = rng.uniform(-half, half, (8000, 3))
        face = rng.integers(0, 3, 8000)
        points[np.arange(8000), face] = half[face] * rng.choice([-1, 1], 8000)
    distance = np.linalg.norm(points[:, None] - centres[None], axis=2) - radii[None]
    assert (distance.min(axis=1) <= 1e-12).all()


def test_bound_never_exceeds_drakes_margin(cage_checker):
    # Where the bound is positive it is a lower bound of the margin (Drake's
    # signed distances, padded, over the same pairs).
    checker = cage_checker
    delta = checker.screen_margin
    Q = _random_configs(np.random.default_rng(2), 400)
    bound = checker.sphere_bound.margins(Q, cap=np.inf)
    positive = 0
    for q, b in zip(Q, bound, strict=True):
        clearance = checker.checker.CalcRobotClearance(checker.full_q(q), 2.0)
        d = np.asarray(clearance.distances())
        margin = d.min() + delta if len(d) else np.inf
        if b > 0:
            positive += 1
            assert b <= margin + 1e-9
        if margin < 0:
            assert b <= 0  # Penetration is never bounded away.
    assert positive > 50
    # The bound is useful: most configurations Drake clears by delta, it does too.
    drake = np.array([checker.exact_margin(q) >= delta for q in Q[:100]], dtype=bool)
    assert np.mean(bound[:100][drake] >= delta) > 0.8


def test_culling_keeps_the_bound(cage_checker):
    # The coarse level (group bounding spheres) may only lower the bound.
    Q = _random_configs(np.random.default_rng(4), 64)
    full = cage_checker.sphere_bound.margins(Q, cap=np.inf)
    culled = cage_checker.sphere_bound.margins(Q, cap=0.01)
    assert (culled <= full + 1e-12).all()
    both = full >= 0.01
    assert (culled[both] >= 0.01).all()


def test_halfspaces_bound_the_box_distance():
    # A box as the convex hull's half-spaces: equal inside, never above outside.
    half = np.array([0.1, 0.2, 0.05])
    normals = np.vstack([np.eye(3), -np.eye(3)])
    equations = np.column_stack([normals, -np.concatenate([half, half])])
    rng = np.random.default_rng(5)
    p = rng.uniform(-0.4, 0.4, (500, 1, 3))
    box = _sdf("box", p[..., 0], p[..., 1], p[..., 2], half[None])
    convex = _sdf("convex", p[..., 0], p[..., 1], p[..., 2], equations[None])
    assert (convex <= box + 1e-12).all()
    inside = box < 0
    np.testing.assert_allclose(convex[inside], box[inside], atol=1e-12)


def test_sphere_and_drake_checkers_agree_on_configurations(cage_checker):
    plain = MakePandaCollisionChecker(
        scene=MakeHardScene("cage", np.random.default_rng(3))[0],
        config=PlannerConfig(sphere_bound=False),
    )
    assert plain.sphere_bound is None
    Q = _random_configs(np.random.default_rng(6), 60)
    np.testing.assert_array_equal(cage_checker.check_configs(Q), plain.check_configs(Q))
    assert cage_checker.sphere_checks > 0
