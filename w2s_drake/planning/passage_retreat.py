"""Passage retreat: the hand slides out of a narrow passage along it, not across it.

A goal deep in a shelf, a cubby or under a board puts the hand in a passage whose
axis is only roughly the hand's own: the IK goals are up to 10 degrees off it, and
backing out along -z_hand at a fixed orientation runs the hand into a side wall (or
the wrist into the table) after 0-15 cm, where 25-30 cm are needed (measured on the
quick hard set's deep shelves, docs/planning.md). The passage's walls are what the
robot is close to, so their directions come from Drake's signed-distance gradients:
at each step, every robot pair with a margin below ``sense`` gives, through the
damped least-squares map of the TCP Jacobian, the first-order change of its
distance per metre of TCP travel at the held orientation (for a pair on the hand
that is the wall's normal). The step's direction is the one closest to the nominal
(-z_hand out, then up) along which none of them closes and those below ``keep``
open; between two parallel walls that is the passage's axis. Each link of the chain
is certified with ``check_edge`` like any other tree edge, and the chain stops at
the first link that is not.
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.solvers import ClarabelSolver, MathematicalProgram

from w2s_drake.planning.collision_checker import PandaCollisionChecker

_SOLVER = ClarabelSolver()


def rotation_error_W(R_W0, R_W1) -> np.ndarray:
    """Small-angle rotation (world frame, rad) that takes R_W1 back to R_W0."""
    R_err = R_W0 @ R_W1.T
    return 0.5 * np.array(
        [
            R_err[2, 1] - R_err[1, 2],
            R_err[0, 2] - R_err[2, 0],
            R_err[1, 0] - R_err[0, 1],
        ]
    )


def near_pairs(
    checker: PandaCollisionChecker, q: np.ndarray, sense: float
) -> tuple[np.ndarray, np.ndarray]:
    """Robot-environment pairs with a margin below ``sense`` at q, with gradients.

    From SceneGraph's signed distances (witness points and normals) and the
    robot point's translational Jacobian, not from CalcRobotClearance's
    Jacobians: on the quick hard set those had the wrong sign for some finger /
    target and hand / wall pairs (finite differences agreed with these instead).

    Returns:
        (margins (K,) m: distance minus the clearance, J (K, 7): the gradient of
        each pair's distance in the arm joints).
    """
    collision = checker.checker
    plant = collision.plant()
    context = collision.UpdatePositions(checker.full_q(q))
    query = collision.model_context().GetQueryObject()
    inspector = query.inspector()
    clearance = checker.config.clearance
    margins, rows = [], []
    arm = checker.arm_velocities
    checker.distance_queries += 1
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(clearance + sense):
        body_A = plant.GetBodyFromFrameId(inspector.GetFrameId(pair.id_A))
        body_B = plant.GetBodyFromFrameId(inspector.GetFrameId(pair.id_B))
        robot_A, robot_B = (
            collision.IsPartOfRobot(body_A),
            collision.IsPartOfRobot(body_B),
        )
        if robot_A == robot_B or collision.IsCollisionFilteredBetween(body_A, body_B):
            continue
        margin = pair.distance - clearance
        if margin >= sense:
            continue
        # The robot's witness point in its body frame, and the normal from the
        # environment to the robot (world).
        if robot_A:
            body, n_W = body_A, pair.nhat_BA_W
            p_BodyC = inspector.GetPoseInFrame(pair.id_A) @ pair.p_ACa
        else:
            body, n_W = body_B, -pair.nhat_BA_W
            p_BodyC = inspector.GetPoseInFrame(pair.id_B) @ pair.p_BCb
        J_v = plant.CalcJacobianTranslationalVelocity(
            context,
            JacobianWrtVariable.kV,
            body.body_frame(),
            p_BodyC,
            plant.world_frame(),
            plant.world_frame(),
        )
        margins.append(margin)
        rows.append(n_W @ J_v[:, arm])
    if not margins:
        return np.zeros(0), np.zeros((0, 7))
    return np.array(margins), np.array(rows)


def slide_direction(
    G: np.ndarray,
    margins: np.ndarray,
    d_nominal: np.ndarray,
    *,
    step: float,
    keep: float,
    min_cos: float = 0.5,
) -> np.ndarray | None:
    """The unit direction nearest ``d_nominal`` that keeps the near pairs open.

    To first order a step h along d changes pair k's margin by ``h G[k] d``. A
    three-variable QP (Drake's MathematicalProgram, Clarabel) minimises
    ``|d - d_nominal|^2`` subject to, in turn until one is feasible: (1) pairs
    below ``keep`` open by a quarter of their shortfall, the others close to
    ``keep`` at most; (2) pairs below ``keep`` do not close; (3) no pair loses
    more than half its margin. The solution is normalised. This only steers the
    chain: every link is certified afterwards.

    Args:
        G: (K, 3) rates of change of the near pairs' margins per metre of TCP
            travel along each world axis.
        margins: (K,) their margins, m.
        d_nominal: (3,) unit direction wanted.
        step: TCP travel of the step, m.
        keep: The margin the pairs are steered towards, m.
        min_cos: Solutions more than acos(min_cos) off d_nominal (or shorter than
            min_cos, i.e. mostly cancelled by the walls) count as blocked.
    Returns:
        (3,) unit direction, or None when blocked.
    """
    d_nominal = np.asarray(d_nominal, dtype=float)
    close_to_keep = np.minimum((keep - margins) / step, 0.0)
    bounds = (
        np.where(margins < keep, (keep - margins) / (4 * step), close_to_keep),
        close_to_keep,
        -margins / (2 * step),
    )
    if len(G) == 0 or np.all(G @ d_nominal >= bounds[0]):
        return d_nominal
    for lower in bounds:
        prog = MathematicalProgram()
        d = prog.NewContinuousVariables(3, "d")
        prog.AddQuadraticErrorCost(np.eye(3), d_nominal, d)
        prog.AddLinearConstraint(G, lower, np.full(len(G), np.inf), d)
        result = _SOLVER.Solve(prog)
        if not result.is_success():
            continue
        d_star = result.GetSolution(d)
        norm = float(np.linalg.norm(d_star))
        if norm < min_cos or d_star @ d_nominal < min_cos * norm:
            continue
        return d_star / norm
    return None


def passage_retreat(
    checker: PandaCollisionChecker,
    q: np.ndarray,
    *,
    direction_W: np.ndarray,
    distance: float,
    step: float = 0.05,
    sense: float = 0.05,
    keep: float = 0.02,
    damping: float = 1e-4,
    rotation_weight: float = 1.0,
    newton_steps: int = 2,
    limit_rotation_scale: float = 0.2,
) -> np.ndarray:
    """A certified chain from q moving the TCP about direction_W, sliding along walls.

    Args:
        checker: The scene's checker.
        q: (7,) a collision-free configuration, rad.
        direction_W: The nominal direction of the TCP's travel (world frame).
        distance: TCP travel asked for, m.
        step: TCP travel per link, m.
        sense: Pairs with a margin below this constrain the direction, m.
        keep: The margin near pairs are steered towards (slide_direction), m.
        damping: Damped least-squares regularisation.
        rotation_weight: Weight of orientation error against position (m/rad).
        newton_steps: Least-squares iterations per link.
        limit_rotation_scale: rotation_weight's factor while a joint is on its
            limit.
    Returns:
        (M, 7): q, then each configuration whose link from the previous one is
        certified free (M >= 1).
    """
    q_k = np.asarray(q, dtype=float)
    d_nominal = np.asarray(direction_W, dtype=float)
    d_nominal = d_nominal / np.linalg.norm(d_nominal)
    d_asked = d_nominal
    X_WTcp0, _ = checker.tcp_pose_and_jacobian(q_k)
    R_W0 = X_WTcp0.rotation().matrix()
    weights = np.array([rotation_weight] * 3 + [1.0] * 3)
    limit_weights = np.array([limit_rotation_scale] * 3 + [1.0] * 3)
    chain = [q_k]
    for _ in range(int(round(distance / step))):
        # The near pairs' distance rates per unit TCP travel, orientation held.
        margins, J_pairs = near_pairs(checker, q_k, sense)
        X_WTcp, J = checker.tcp_pose_and_jacobian(q_k)
        Jw = J * weights[:, None]
        # dq = M @ (weighted twist error): the least-squares step used below.
        M = Jw.T @ np.linalg.inv(Jw @ Jw.T + damping * np.eye(6))
        G = (J_pairs @ M)[:, 3:] if len(margins) else np.zeros((0, 3))
        d = slide_direction(G, margins, d_nominal, step=step, keep=keep)
        if d is None or d @ d_asked < 0.5:  # Blocked, or turned 60 degrees away.
            break
        # The passage's direction found so far is the next step's nominal one.
        d_nominal = d
        p_target = X_WTcp.translation() + step * d
        q_next = q_k
        for _ in range(newton_steps):
            X, J = checker.tcp_pose_and_jacobian(q_next)
            w = rotation_error_W(R_W0, X.rotation().matrix())
            # A joint on its limit leaves six, often near a singularity: the
            # position along the passage then wins over the orientation.
            on_limit = (q_next <= checker.q_lower) | (q_next >= checker.q_upper)
            step_weights = weights * (limit_weights if on_limit.any() else 1.0)
            error = np.concatenate([w, p_target - X.translation()]) * step_weights
            q_next = _limited_step(
                J * step_weights[:, None],
                error,
                q_next,
                checker.q_lower,
                checker.q_upper,
                damping,
            )
        if not checker.check_edge(q_k, q_next):
            break
        chain.append(q_next)
        q_k = q_next
    return np.array(chain)


def _limited_step(
    J: np.ndarray,
    error: np.ndarray,
    q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    damping: float,
) -> np.ndarray:
    """q plus a damped least-squares step for J dq = error within the joint limits.

    A joint the step would push past its limit is held there and the step
    solved again with the others (clipping afterwards instead turns the hand: a
    deep-shelf goal on joint 6's limit hit the side wall after 15 cm).
    """
    free = np.ones(len(q), dtype=bool)
    q_new = q
    for _ in range(len(q)):
        held = np.where(free, 0.0, np.clip(q, lower, upper) - q)
        rest = error - J @ held
        Jf = J[:, free]
        dq = held.copy()
        dq[free] = Jf.T @ np.linalg.solve(Jf @ Jf.T + damping * np.eye(len(J)), rest)
        q_new = q + dq
        out = free & ((q_new < lower) | (q_new > upper))
        if not out.any():
            return q_new
        free &= ~out
    return np.clip(q_new, lower, upper)
