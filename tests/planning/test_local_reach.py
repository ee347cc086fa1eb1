"""Configuration-dependent reach bounds against Drake's kinematics."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.geometry import Box, Capsule, Cylinder, Sphere

from w2s_drake.planning.edge_certificate import StraightMotion, advance
from w2s_drake.planning.local_reach import LocalReach
from w2s_drake.planning.planner import MakePandaCollisionChecker
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.robot.panda import ARM_JOINTS, Q_HOME, Q_LOWER, Q_UPPER


@pytest.fixture(scope="module")
def robot():
    """The checker of the robot alone and, per robot collision geometry, points."""
    checker = MakePandaCollisionChecker(scene=None, config=PlannerConfig())
    plant = checker.checker.plant()
    inspector = checker.checker.model().scene_graph().model_inspector()
    rng = np.random.default_rng(0)
    geometries = []
    for body in plant.GetBodiesKinematicallyAffectedBy(
        [plant.GetJointByName(ARM_JOINTS[0]).index()]
    ):
        for g in plant.GetCollisionGeometriesForBody(plant.get_body(body)):
            points = _surface_points(inspector.GetShape(g), rng, 300)
            X_BG = inspector.GetPoseInFrame(g)
            geometries.append((plant.get_body(body), X_BG @ points.T))
    assert len(geometries) > 5
    return checker, geometries


def _surface_points(shape, rng, n: int) -> np.ndarray:
    """n points on the surface of a sphere, capsule, cylinder or box (n, 3)."""
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    if isinstance(shape, Sphere):
        return shape.radius() * u
    if isinstance(shape, (Capsule, Cylinder)):
        r, h = shape.radius(), shape.length() / 2
        theta, z = rng.uniform(0, 2 * np.pi, n), rng.uniform(-h, h, n)
        side = np.column_stack([r * np.cos(theta), r * np.sin(theta), z])
        caps = r * u if isinstance(shape, Capsule) else np.zeros((n, 3))
        caps[:, 2] += np.sign(u[:, 2]) * h
        return np.vstack([side, caps])[rng.permutation(2 * n)[:n]]
    if isinstance(shape, Box):
        half = np.array([shape.width(), shape.depth(), shape.height()]) / 2
        points = rng.uniform(-half, half, (n, 3))
        face = rng.integers(0, 3, n)
        points[np.arange(n), face] = half[face] * rng.choice([-1, 1], n)
        return points
    raise AssertionError(f"no sampler for {type(shape).__name__}")


def _world_points(checker, geometries, q: np.ndarray) -> list[np.ndarray]:
    """Each geometry's points in the world at arm configuration q: [(3, n)]."""
    plant = checker.checker.plant()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, checker.full_q(q))
    out = []
    for body, p_BP in geometries:
        X_WB = plant.EvalBodyPoseInWorld(context, body)
        out.append(X_WB.rotation().matrix() @ p_BP + X_WB.translation()[:, None])
    return out


def _configs(rng, n):
    uniform = rng.uniform(Q_LOWER, Q_UPPER, size=(n // 2, 7))
    near = np.clip(Q_HOME + rng.normal(0.0, 0.5, (n - n // 2, 7)), Q_LOWER, Q_UPPER)
    return np.vstack([uniform, near])


def test_reach_bounds_every_point_distance_from_each_axis(robot):
    checker, geometries = robot
    plant = checker.checker.plant()
    context = plant.CreateDefaultContext()
    reach: LocalReach = checker.local_reach
    Q = _configs(np.random.default_rng(1), 40)
    r = reach(Q)
    assert r.shape == (40, 7)
    tightest = np.inf
    for n, q in enumerate(Q):
        plant.SetPositions(context, checker.full_q(q))
        points = _world_points(checker, geometries, q)
        for i, name in enumerate(ARM_JOINTS):
            joint = plant.GetJointByName(name)
            X_WJ = joint.frame_on_child().CalcPoseInWorld(context)
            axis = X_WJ.rotation().matrix() @ joint.revolute_axis()
            outboard = set(plant.GetBodiesKinematicallyAffectedBy([joint.index()]))
            for (body, _), p in zip(geometries, points, strict=True):
                if body.index() not in outboard:
                    continue
                d = p - X_WJ.translation()[:, None]
                off = np.linalg.norm(d - np.outer(axis, axis @ d), axis=0)
                assert off.max() <= r[n, i] + 1e-9
                tightest = min(tightest, r[n, i] - off.max())
    # Never below the truth, and tight: the cover sticks out by millimetres.
    assert tightest < 0.01
    # Smaller than the configuration-independent bound on average.
    assert (r.mean(axis=0) < 0.8 * checker.bounds.joint_reach).all()


@pytest.mark.parametrize("scale", [0.05, 0.3, 1.5])
def test_edge_travel_bounds_every_point_motion(robot, scale):
    # Along straight edges, no sampled robot point moves farther from q(s0)
    # within [s0, s1] than the edge's travel bound for [s0, s1].
    checker, geometries = robot
    rng = np.random.default_rng(int(scale * 100))
    ratios = []
    for q1 in _configs(rng, 6):
        q2 = np.clip(q1 + rng.normal(0.0, scale, 7), Q_LOWER, Q_UPPER)
        motion = StraightMotion(
            q1, q2, checker.bounds.joint_reach, checker.reach_at(np.stack([q1, q2]))
        )
        plain = StraightMotion(q1, q2, checker.bounds.joint_reach)
        s = np.linspace(0.0, 1.0, 81)
        P = [
            np.concatenate(_world_points(checker, geometries, q), axis=1)
            for q in motion.values(s)
        ]
        for a in range(0, 81, 8):
            moved = np.array(
                [np.linalg.norm(P[b] - P[a], axis=0).max() for b in range(a, 81)]
            )
            bound = motion.travel(np.full(81 - a, s[a]), s[a:])
            assert (moved <= bound + 1e-9).all()
        # Adjacent intervals add up (the placement of the first samples uses it).
        np.testing.assert_allclose(
            motion.travel(np.array([0.0, 0.3]), np.array([0.3, 1.0])).sum(),
            motion.travel(np.array([0.0]), np.array([1.0]))[0],
        )
        ratios.append(
            motion.travel(np.zeros(1), np.ones(1))[0]
            / plain.travel(np.zeros(1), np.ones(1))[0]
        )
    assert max(ratios) <= 1.0 + 1e-12
    if scale < 1.0:  # Short edges: much tighter than the global bound.
        assert np.mean(ratios) < 0.8


@pytest.mark.parametrize("margin", [0.003, 0.02])
def test_advance_step_bounds_every_point_motion(robot, margin):
    # Conservative advancement (RRT-Connect's moves from a node inside the screen):
    # within the step advance() returns, no sampled robot point moves farther from
    # q(s) than the margin; the step is never shorter than the global bound's and
    # is longer on average.
    checker, geometries = robot
    R = checker.bounds.joint_reach
    rng = np.random.default_rng(7)
    gains = []
    for q1 in _configs(rng, 8):
        dq = rng.normal(0.0, 0.4, 7)
        r1 = checker.reach_at(q1[None])[0]
        length = float(np.abs(dq) @ R)
        assert advance(dq, R, None, 0.0, margin) == pytest.approx(margin / length)
        for s in (0.0, 0.4):
            h = advance(dq, R, r1, s, margin)
            assert h >= margin / length - 1e-15
            gains.append(h * length / margin)
            p0 = np.concatenate(_world_points(checker, geometries, q1 + s * dq), axis=1)
            for t in np.linspace(0.0, 1.0, 11)[1:]:
                p = np.concatenate(
                    _world_points(checker, geometries, q1 + (s + t * h) * dq), axis=1
                )
                assert np.linalg.norm(p - p0, axis=0).max() <= margin + 1e-9
    assert np.mean(gains) > 1.2


def test_local_reach_off_gives_the_global_bound():
    checker = MakePandaCollisionChecker(
        scene=None, config=PlannerConfig(local_reach=False)
    )
    assert checker.local_reach is None
    assert checker.reach_at(np.stack([Q_HOME, Q_HOME])) is None


def test_a_full_reach_cache_keeps_the_rows_it_found(robot):
    # Over 4096 entries the cache starts afresh; a batch with one row cached and
    # one not, asked at that moment, still gets both (it once raised KeyError,
    # met by OMPL on the wall query after some thousand edge checks).
    checker, _ = robot
    q2 = Q_HOME + 0.1
    expected = checker.local_reach(np.stack([Q_HOME, q2]))
    checker.reach_at(Q_HOME[None])
    for k in range(4097):
        checker._reach_cache[k.to_bytes(8, "little")] = expected[0]
    r = checker.reach_at(np.stack([Q_HOME, q2]))
    np.testing.assert_allclose(np.stack(r), expected)
    assert len(checker._reach_cache) == 2
