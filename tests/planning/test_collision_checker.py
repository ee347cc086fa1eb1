import numpy as np
import pytest
from pydrake.common.schema import Transform

from w2s_drake.planning.collision_checker import MakePlanningDiagram
from w2s_drake.planning.edge_certificate import StraightMotion, _bisection_order
from w2s_drake.planning.planner import MakePandaCollisionChecker
from w2s_drake.planning.planner_config import PlannerConfig
from w2s_drake.robot.panda import Q_HOME
from w2s_drake.scenes.spec import SceneObject, SceneSpec, Sphere


def test_edge_step_follows_from_geometry(wall_checker):
    bounds = wall_checker.bounds
    # Every arm joint carries geometry; inboard joints reach further.
    assert np.all(bounds.joint_reach > 0.1)
    assert bounds.joint_reach[0] >= bounds.joint_reach[-1]
    # The Panda reaches ~1 m from joint 1: the chain bound must cover that.
    assert bounds.joint_reach[0] > 1.0
    # Samples 2 delta of robot-point travel apart; the worst-case joint step.
    delta = wall_checker.config.screen_margin
    assert wall_checker.max_displacement == pytest.approx(2 * delta)
    assert wall_checker.edge_step == pytest.approx(2 * delta / bounds.reach_norm)


def test_full_q_writes_arm_and_holds_fingers(wall_checker, q_left):
    # The planning plant has the scene welded: 7 arm + 2 finger positions.
    q = wall_checker.full_q(Q_HOME)
    assert q.shape == (9,)
    arm = wall_checker._arm
    np.testing.assert_array_equal(q[arm], Q_HOME)
    fingers = np.setdiff1d(np.arange(9), arm)
    np.testing.assert_allclose(q[fingers], wall_checker.config.finger_width / 2)
    batch = wall_checker.full_q(np.stack([Q_HOME, q_left]))
    assert batch.shape == (2, 9)
    np.testing.assert_array_equal(batch[1, arm], q_left)


def _drake_distances(scene, q_full) -> dict[tuple[str, str], float]:
    """Drake's own signed distances per body pair (QueryObject, no padding)."""
    diagram, _ = MakePlanningDiagram(scene=scene)
    context = diagram.CreateDefaultContext()
    plant = diagram.plant()
    plant.SetPositions(plant.GetMyContextFromRoot(context), q_full)
    sg = diagram.scene_graph()
    query = sg.get_query_output_port().Eval(sg.GetMyContextFromRoot(context))
    inspector = query.inspector()
    out = {}
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(0.05):
        names = [
            plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name()
            for g in (pair.id_A, pair.id_B)
        ]
        key = tuple(sorted(names))
        out[key] = min(out.get(key, np.inf), pair.distance)
    return out


def test_configs_and_pairs(wall_scene, wall_checker, q_left, q_right):
    assert wall_checker.check_config(Q_HOME)
    assert wall_checker.check_config(q_left) and wall_checker.check_config(q_right)
    q_in_wall = 0.5 * (q_left + q_right)  # Joint 1 at 0: the hand inside the wall.
    free = wall_checker.check_configs(np.stack([Q_HOME, q_in_wall]))
    assert free.tolist() == [True, False]
    clearance = wall_checker.config.clearance
    # Near the wall (joint 1 between the two), in and out of the clearance: every
    # listed distance is Drake's own, and exactly the pairs closer than 1 cm.
    for j1 in (0.0, 0.16, 0.2, 0.22, 0.3):
        q = q_left.copy()
        q[0] = j1
        pairs = wall_checker.colliding_pairs(q)
        truth = _drake_distances(wall_scene(), wall_checker.full_q(q))
        inside = {k: d for k, d in truth.items() if d < clearance}
        assert {tuple(sorted(p[:2])) for p in pairs} == set(inside)
        for robot, other, d in pairs:
            assert d == pytest.approx(inside[tuple(sorted((robot, other)))], abs=1e-6)
        assert wall_checker.check_config(q) == (not inside)
        if j1 == 0.0:
            assert pairs and pairs[0][2] < 0 and "wall" in pairs[0][1]
    # A pair 1-2 cm away (inside the checker's screen, outside the clearance) is
    # not listed: the distances are not read as padded twice.
    q = q_left.copy()
    q[0] = 0.22
    truth = _drake_distances(wall_scene(), wall_checker.full_q(q))
    assert any(clearance < d < 2 * clearance for d in truth.values())


def _pin_scene(p_WP) -> SceneSpec:
    """A 1 mm sphere (a pin) at p_WP, nothing else but the table."""
    scene = SceneSpec()
    scene.obstacles.append(
        SceneObject(
            name="pin",
            shape=Sphere(radius=0.001),
            X_WO=Transform(translation=list(p_WP)),
            mass=0.1,
        )
    )
    return scene


# An edge along which the hand's corner grazes a pin between two samples of the
# former discrete check (every robot point <= 2.8 cm apart at clearance 0): all its
# samples are free, yet the corner enters the pin by 0.5 mm in between.
GRAZE_Q1 = np.array(
    [0.4815180, 0.8748042, -0.0144997, -1.1782525, -0.0060056, 2.2347932, 0.4658300]
)
GRAZE_Q2 = np.array(
    [-0.4770006, 0.8460672, -0.0731576, -1.1463650, 0.0598607, 2.2594446, 0.4738880]
)
GRAZE_PIN = [0.8705408, -0.0464348, 0.2700095]


def _dense_min_margin(checker, q1, q2, travel=0.0005) -> float:
    """The smallest exact margin along q1 -> q2, sampled every 0.5 mm of travel."""
    n = int(np.ceil(checker.displacement_bound(q2 - q1) / travel))
    s = np.linspace(0.0, 1.0, n + 1)
    return min(checker.exact_margin(q1 + t * (q2 - q1)) for t in s)


@pytest.mark.parametrize("spheres", [False, True])
def test_grazing_edge_is_not_certified(spheres):
    checker = MakePandaCollisionChecker(
        scene=_pin_scene(GRAZE_PIN),
        config=PlannerConfig(clearance=0.0, sphere_bound=spheres),
    )
    # The former check: samples <= 2.8 cm of travel apart, each free.
    n = int(np.ceil(checker.displacement_bound(GRAZE_Q2 - GRAZE_Q1) / 0.028))
    s = np.linspace(0.0, 1.0, n + 1)
    coarse = GRAZE_Q1 + s[:, None] * (GRAZE_Q2 - GRAZE_Q1)
    assert min(checker.exact_margin(q) for q in coarse) > 0
    assert _dense_min_margin(checker, GRAZE_Q1, GRAZE_Q2) < 0
    assert not checker.check_edge(GRAZE_Q1, GRAZE_Q2)
    alpha = checker.measure_edge(GRAZE_Q1, GRAZE_Q2)
    assert 0.0 < alpha < 1.0
    assert (
        _dense_min_margin(checker, GRAZE_Q1, GRAZE_Q1 + alpha * (GRAZE_Q2 - GRAZE_Q1))
        >= 0
    )


@pytest.mark.parametrize("spheres", [False, True])
def test_thin_board_is_not_stepped_over(wall_scene, q_left, q_right, spheres):
    # A 2 mm board between two free configurations, no clearance.
    checker = MakePandaCollisionChecker(
        scene=wall_scene(thickness=0.002, height=0.3),
        config=PlannerConfig(clearance=0.0, sphere_bound=spheres),
    )
    assert checker.check_config(q_left) and checker.check_config(q_right)
    assert not checker.check_edge(q_left, q_right)
    alpha = checker.measure_edge(q_left, q_right)
    assert 0.0 < alpha < 0.5  # The board is at joint 1 = 0, half way.
    assert not checker.check_edges(q_left[None], q_right[None])[0]


@pytest.mark.parametrize("spheres", [False, True])
def test_edges_close_to_an_obstacle_are_certified_exactly(wall_scene, q_left, spheres):
    # The hand slides past the wall's end 3-8 mm inside the screen's margin: the
    # boolean screen fails there, Drake's distances prove the edge (or not).
    checker = MakePandaCollisionChecker(
        scene=wall_scene(), config=PlannerConfig(clearance=0.005, sphere_bound=spheres)
    )
    rng = np.random.default_rng(0)
    accepted = 0
    for _ in range(12):
        q1 = q_left.copy()
        q1[0] = rng.uniform(0.17, 0.25)
        q2 = q1 + rng.normal(0.0, 0.05, 7)
        q2[0] = q1[0] + rng.uniform(-0.02, 0.02)
        if not (checker.check_config(q1) and checker.check_config(q2)):
            continue
        dense = _dense_min_margin(checker, q1, q2)
        certified = checker.check_edge(q1, q2)
        assert not certified or dense >= 0
        accepted += certified and dense < checker.screen_margin
    assert accepted > 0  # Some edges needed the exact distances and passed.
    assert checker.distance_queries > 0


@pytest.mark.parametrize("spheres", [False, True])
def test_goal_close_to_an_obstacle_can_be_left(wall_scene, q_left, spheres):
    # A goal 2 mm from the wall (inside the screen): the tree grows out of it.
    checker = MakePandaCollisionChecker(
        scene=wall_scene(), config=PlannerConfig(clearance=0.0, sphere_bound=spheres)
    )
    q = q_left.copy()
    lo, hi = 0.0, 0.5  # Bisect joint 1 for a margin of ~2 mm.
    for _ in range(30):
        q[0] = 0.5 * (lo + hi)
        m = checker.exact_margin(q)
        lo, hi = (q[0], hi) if m < 0.002 else (lo, q[0])
    assert 0.0015 < checker.exact_margin(q) < checker.screen_margin
    away = q.copy()
    away[0] += 0.4
    assert checker.measure_edge(q, away) == 1.0
    assert checker.check_edge(q, away) and checker.check_edge(away, q)


def test_extend_edge_bounds_its_stop_and_reuses_a_known_margin(
    wall_checker, q_left, q_right
):
    # Through the wall: the move stops on a screened sample, whose margin bound it
    # reports (RRT-Connect keeps it per node); a known margin of the start is not
    # checked again.
    wall_checker.reset_counters()
    alpha, m = wall_checker.extend_edge(q_left, q_right)
    asked = wall_checker.configurations_checked
    assert 0.0 < alpha < 1.0
    q_stop = q_left + alpha * (q_right - q_left)
    assert 0.0 < m <= wall_checker.exact_margin(q_stop) + 1e-12
    wall_checker.reset_counters()
    known = wall_checker.extend_edge(q_left, q_right, margin_1=m)
    assert known == (alpha, m)
    assert wall_checker.configurations_checked == asked - 1


def test_advancement_from_inside_the_screen_uses_local_reach(wall_scene, q_left):
    # A start 2 mm from the wall: the conservative advancement's steps are bounded
    # by the start's link geometry (local_reach.py), so it needs fewer margins.
    counts = {}
    for local in (False, True):
        checker = MakePandaCollisionChecker(
            scene=wall_scene(), config=PlannerConfig(clearance=0.0, local_reach=local)
        )
        q = q_left.copy()
        lo, hi = 0.0, 0.5
        for _ in range(30):
            q[0] = 0.5 * (lo + hi)
            lo, hi = (q[0], hi) if checker.exact_margin(q) < 0.002 else (lo, q[0])
        away = q.copy()
        away[0] += 0.4
        checker.reset_counters()
        assert checker.measure_edge(q, away) == 1.0
        counts[local] = checker.configurations_checked
    assert counts[True] < counts[False]


def test_bisection_order_covers_every_sample_once():
    for n in (1, 2, 3, 7, 8, 100):
        order = _bisection_order(n)
        np.testing.assert_array_equal(np.sort(order), np.arange(n))
    # Ends first, then the middle.
    assert _bisection_order(9)[:3].tolist() == [0, 8, 4]


def test_tcp_jacobian_matches_finite_differences(wall_checker):
    X, J = wall_checker.tcp_pose_and_jacobian(Q_HOME)
    assert J.shape == (6, 7)
    dq = np.zeros(7)
    dq[1] = 1e-6
    X2, _ = wall_checker.tcp_pose_and_jacobian(Q_HOME + dq)
    v = (X2.translation() - X.translation()) / 1e-6
    np.testing.assert_allclose(v, J[3:, 1], atol=1e-4)


def test_configurations_checked_are_counted(wall_scene, q_left):
    # Drake's counts, without the sphere cover (which spares most of them: below).
    wall_checker = MakePandaCollisionChecker(scene=wall_scene(), config=PlannerConfig())
    q_goal = q_left + np.array([0.4, -0.2, 0.0, 0.3, 0.0, 0.0, 0.5])  # A free edge.
    n = int(
        np.ceil(
            wall_checker.displacement_bound(q_goal - q_left)
            / wall_checker.max_displacement
        )
    )
    # A straight edge is sampled on distances, 2 x margin_horizon of travel apart
    # (halved only near obstacles): far fewer samples than the screen's n + 1;
    # travel is bounded from the ends' link geometry (local_reach.py), tighter
    # than the configuration-independent bound.
    wall_checker.reset_counters()
    assert wall_checker.check_edge(q_left, q_goal)
    gap = 2 * wall_checker.margin_horizon
    n_far = int(np.ceil(wall_checker.displacement_bound(q_goal - q_left) / gap))
    motion = StraightMotion(
        q_left,
        q_goal,
        wall_checker.bounds.joint_reach,
        wall_checker.reach_at(np.stack([q_left, q_goal])),
    )
    n_local = int(np.ceil(motion.travel(np.zeros(1), np.ones(1))[0] / gap))
    assert n_local < n_far
    assert wall_checker.configurations_checked >= n_local + 1
    assert wall_checker.configurations_checked < n + 1
    assert wall_checker.distance_queries <= wall_checker.configurations_checked
    wall_checker.reset_counters()
    assert wall_checker.measure_edge(q_left, q_goal) == 1.0
    assert n - 1 <= wall_checker.configurations_checked - 2 <= n + 1
    assert (wall_checker.config_checks, wall_checker.edge_checks) == (0, 1)


def test_sphere_cover_spares_drake_in_the_open(wall_scene, q_left):
    wall_checker = MakePandaCollisionChecker(
        scene=wall_scene(), config=PlannerConfig(sphere_bound=True)
    )
    q_goal = q_left + np.array([0.4, -0.2, 0.0, 0.3, 0.0, 0.0, 0.5])  # A free edge.
    steps = wall_checker.displacement_bound(q_goal - q_left) / (
        wall_checker.max_displacement
    )
    wall_checker.reset_counters()
    assert wall_checker.measure_edge(q_left, q_goal) == 1.0
    assert wall_checker.sphere_checks >= steps / 2  # Short tail chunks: Drake.
    assert wall_checker.configurations_checked < wall_checker.sphere_checks / 2
    # Batches of configurations: the bound first, Drake for what it cannot clear.
    wall_checker.reset_counters()
    Q = q_left + np.random.default_rng(0).normal(0.0, 0.05, (32, 7))
    free = wall_checker.check_configs(Q)
    assert wall_checker.sphere_checks == 32
    assert wall_checker.configurations_checked < 32
    assert free.all()


def test_clearance_rows_point_away_from_the_wall(wall_scene, q_left, q_right):
    # The configuration furthest along q_left -> q_right before the wall: its
    # closest pairs are inside 2 cm; each row's direction raises that margin.
    checker = MakePandaCollisionChecker(scene=wall_scene(), config=PlannerConfig())
    alpha = checker.measure_edge(q_left, q_right)
    assert 0 < alpha < 1
    q = q_left + alpha * (q_right - q_left)
    A, b = checker.clearance_rows(q, 0.02)
    assert len(A) > 0 and (b > 0).all() and (b <= 0.02).all()
    np.testing.assert_allclose(np.linalg.norm(A, axis=1), 1.0)
    m0 = checker.exact_margin(q)
    for row in A:
        assert checker.exact_margin(q + 1e-3 * row) > m0 - 1e-6
    # Far from everything there is nothing to keep clear.
    A_far, _ = checker.clearance_rows(q_left, 0.02)
    assert len(A_far) == 0 or checker.exact_margin(q_left) < 0.02
