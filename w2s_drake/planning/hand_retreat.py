"""Hand retreat: a short escape of the hand along its axis, then up.

Reaching goals in shelves, cubbies and boxes put the hand in a narrow space it can
only have entered along its approach axis (the hand's z axis, which points along the
fingers). Uniform sampling rarely finds that corridor, so before RRT-Connect the
planner seeds the goal's (and the start's) tree with a chain of configurations that
back the TCP out along -z_hand at a fixed orientation (damped least-squares steps on
the TCP Jacobian), kept up to the first collision, then straight up from there.
Every link of the chain is checked with the collision checker like any other tree
edge, in order, up to the first blocked one; from there the chain may go on while
keeping the robot's closest pairs clear (``keep_clear``: the hand slides off a wall
it would graze).
"""

from __future__ import annotations

import numpy as np

from w2s_drake.planning.collision_checker import PandaCollisionChecker
from w2s_drake.planning.passage_retreat import passage_retreat, rotation_error_W


def hand_retreat(
    checker: PandaCollisionChecker,
    q: np.ndarray,
    *,
    distance: float,
    step: float = 0.05,
    keep_clear: float = 0.0,
    slide: bool = False,
) -> np.ndarray:
    """Out along -z_hand, then straight up: a chain from q towards open space.

    Out along the hand's axis leaves a shelf or cubby the way the hand went in; up
    then clears the structure and the clutter (and, for a hand pointing down, simply
    goes on). When the hand's axis is blocked at once (a tilted hand between walls),
    the chain goes straight up from q.

    Args:
        distance: How far each of the two legs goes at most, m.
        step: TCP travel between chain configurations, m.
        keep_clear: retreat_along's: pairs whose margin is below this also ask
            to rise to it, so the hand slides off a wall it would graze, m.
        slide: Both legs slide along the walls they pass
            (passage_retreat.py) instead of keeping their direction.
    Returns:
        (M, 7) collision-free chain starting at q (M >= 1).
    """
    X_WTcp, _ = checker.tcp_pose_and_jacobian(q)

    def leg(q_from, direction_W):
        if slide:
            return passage_retreat(
                checker, q_from, direction_W=direction_W, distance=distance, step=step
            )
        return retreat_along(
            checker,
            q_from,
            direction_W=direction_W,
            distance=distance,
            step=step,
            keep_clear=keep_clear,
        )

    out = leg(q, -X_WTcp.rotation().matrix()[:, 2])
    up = leg(out[-1], np.array([0.0, 0.0, 1.0]))
    return np.concatenate([out, up[1:]])


def retreat_along(
    checker: PandaCollisionChecker,
    q: np.ndarray,
    *,
    direction_W: np.ndarray,
    distance: float,
    step: float = 0.05,
    damping: float = 1e-4,
    rotation_weight: float = 1.0,
    newton_steps: int = 2,
    keep_clear: float = 0.0,
    repair: bool = False,
) -> np.ndarray:
    """Configurations moving the TCP from q along direction_W, orientation held.

    Args:
        checker: The scene's checker.
        q: (7,) a collision-free configuration, rad.
        direction_W: Unit direction of the TCP's travel, world frame.
        distance: How far to retreat, m.
        step: TCP travel per step, m.
        damping: Damped least-squares regularisation.
        rotation_weight: Weight of orientation error against position error (m/rad).
        newton_steps: Least-squares iterations per retreat step.
        repair: Keep clear from the first step (retreat_along calls itself so).
        keep_clear: When > 0 and the chain is blocked before ``distance``, it
            goes on from its last free configuration with every robot pair whose
            margin (collision_checker.py) is below this (m) also asking, in the
            same least-squares step, for its margin to rise to it (Drake's
            signed-distance Jacobians): the hand slides away from a side wall it
            would graze instead of stopping. The free part costs nothing more.
    Returns:
        (M, 7): q itself, then each retreat configuration (clipped to the joint
        limits) whose edge from the previous one is free (M >= 1).
    """
    q = np.asarray(q, dtype=float)
    X_WTcp0, _ = checker.tcp_pose_and_jacobian(q)
    R_W0 = X_WTcp0.rotation().matrix()
    p_W0 = X_WTcp0.translation()
    direction_W = np.asarray(direction_W, dtype=float)
    direction_W = direction_W / np.linalg.norm(direction_W)
    weights = np.array([rotation_weight] * 3 + [1.0] * 3)
    candidates = [q]
    for k in range(1, int(round(distance / step)) + 1):
        # Damped least-squares steps towards the k-th retreat pose.
        p_target = p_W0 + k * step * direction_W
        q_k = candidates[-1]
        for _ in range(newton_steps):
            X_WTcp, J = checker.tcp_pose_and_jacobian(q_k)
            w = rotation_error_W(R_W0, X_WTcp.rotation().matrix())
            error = np.concatenate([w, p_target - X_WTcp.translation()])
            # Orientation is weighted against position (rotation_weight) so the
            # retreat can go on near a joint limit; the position along -z_hand is
            # what opens the corridor.
            Jw, ew = J * weights[:, None], error * weights
            if repair:
                rows, rises = checker.clearance_rows(q_k, keep_clear)
                Jw, ew = np.vstack([Jw, rows]), np.concatenate([ew, rises])
            dq = Jw.T @ np.linalg.solve(Jw @ Jw.T + damping * np.eye(len(ew)), ew)
            q_k = np.clip(q_k + dq, checker.q_lower, checker.q_upper)
        candidates.append(q_k)
    candidates = np.array(candidates)
    if len(candidates) == 1:
        return candidates
    # Keep the chain up to the first blocked link (the links after it are not
    # checked: they cost as much as the free ones).
    n_free = 0
    while n_free < len(candidates) - 1 and checker.check_edge(
        candidates[n_free], candidates[n_free + 1]
    ):
        n_free += 1
    chain = candidates[: n_free + 1]
    left = distance - n_free * step
    if keep_clear > 0 and not repair and n_free < len(candidates) - 1:
        # Blocked: go on from the last free configuration, keeping clear.
        rest = retreat_along(
            checker,
            chain[-1],
            direction_W=direction_W,
            distance=left,
            step=step,
            damping=damping,
            rotation_weight=rotation_weight,
            newton_steps=newton_steps,
            keep_clear=keep_clear,
            repair=True,
        )
        chain = np.concatenate([chain, rest[1:]])
    return chain
