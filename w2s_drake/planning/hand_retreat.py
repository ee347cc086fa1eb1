"""Hand retreat: a short straight-line escape of the hand along its own axis.

Reaching goals in shelves, cubbies and boxes put the hand in a narrow space it can
only have entered along its approach axis (the hand's z axis, which points along the
fingers). Uniform sampling rarely finds that corridor, so before RRT-Connect the
planner seeds the goal's (and the start's) tree with a chain of configurations that
back the TCP out along -z_hand at a fixed orientation (damped least-squares steps on
the TCP Jacobian), kept up to the first collision. Every link of the chain is
checked with the collision checker like any other tree edge.
"""

from __future__ import annotations

import numpy as np

from w2s_drake.planning.collision_checker import PandaCollisionChecker


def hand_retreat(
    checker: PandaCollisionChecker,
    q: np.ndarray,
    *,
    distance: float,
    step: float = 0.05,
    damping: float = 1e-3,
    rotation_weight: float = 0.3,
) -> np.ndarray:
    """Configurations backing the TCP out of q along -z_hand, collision checked.

    Args:
        checker: The scene's checker.
        q: (7,) a collision-free configuration, rad.
        distance: How far to retreat, m.
        step: TCP travel per step, m.
        damping: Damped least-squares regularisation.
        rotation_weight: Weight of orientation error against position error (m/rad).
    Returns:
        (M, 7): q itself, then each retreat configuration (clipped to the joint
        limits) whose edge from the previous one is free (M >= 1).
    """
    q = np.asarray(q, dtype=float)
    X_WTcp0, _ = checker.tcp_pose_and_jacobian(q)
    R_W0 = X_WTcp0.rotation().matrix()
    p_W0, z_W = X_WTcp0.translation(), R_W0[:, 2]
    weights = np.array([rotation_weight] * 3 + [1.0] * 3)
    candidates = [q]
    for k in range(1, int(round(distance / step)) + 1):
        # One damped least-squares step towards the k-th retreat pose; the targets
        # are absolute, so the error left by one step is corrected by the next.
        X_WTcp, J = checker.tcp_pose_and_jacobian(candidates[-1])
        R_err = R_W0 @ X_WTcp.rotation().matrix().T
        # Small-angle rotation error (world frame), enough for a loose weight.
        w = 0.5 * np.array(
            [
                R_err[2, 1] - R_err[1, 2],
                R_err[0, 2] - R_err[2, 0],
                R_err[1, 0] - R_err[0, 1],
            ]
        )
        error = np.concatenate([w, p_W0 - k * step * z_W - X_WTcp.translation()])
        # Orientation is held loosely (weight) so the retreat can go on near a joint
        # limit; the position along -z_hand is what opens the corridor.
        Jw, ew = J * weights[:, None], error * weights
        dq = Jw.T @ np.linalg.solve(Jw @ Jw.T + damping * np.eye(6), ew)
        candidates.append(
            np.clip(candidates[-1] + dq, checker.q_lower, checker.q_upper)
        )
    candidates = np.array(candidates)
    if len(candidates) == 1:
        return candidates
    # One batched check of all links; keep the chain up to the first blocked one.
    free = checker.check_edges(candidates[:-1], candidates[1:])
    n_free = len(free) if free.all() else int(np.argmin(free))
    return candidates[: n_free + 1]
