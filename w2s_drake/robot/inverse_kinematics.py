"""Inverse kinematics of the Panda's TCP with Drake's InverseKinematics."""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.planning import RobotDiagram
from pydrake.solvers import Solve

from w2s_drake.robot import panda


class IkError(RuntimeError):
    """No joint configuration reaches the requested pose."""


def solve_tcp_ik(
    *,
    robot: RobotDiagram,
    model: panda.PandaModel,
    X_WTcp: RigidTransform,
    q_seed: np.ndarray,
    position_tolerance: float = 1e-3,
    angle_tolerance: float = np.deg2rad(1.0),
    gripper_width: float = 2 * panda.FINGER_MAX,
    min_distance: float | None = None,
) -> np.ndarray:
    """The 7 arm joint angles that put panda_tcp at X_WTcp, nearest to q_seed.

    Args:
        robot: a RobotDiagram (diagrams.MakeRobotDiagram) of the Panda and a scene.
        model: the Panda in it.
        X_WTcp: the desired TCP pose in the world.
        q_seed: 7 joint angles to start from and stay close to.
        position_tolerance: metres.
        angle_tolerance: radians.
        gripper_width: finger opening held fixed during the solve.
        min_distance: if set, every collision pair stays at least this far apart.

    Raises:
        IkError: the solver found no configuration within the tolerances.
    """
    plant = robot.plant()
    context = robot.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    ik = InverseKinematics(plant, plant_context, with_joint_limits=True)
    q = ik.q()
    tcp = plant.GetFrameByName(model.tcp_frame, model.instance)
    p = X_WTcp.translation()
    ik.AddPositionConstraint(
        tcp,
        np.zeros(3),
        plant.world_frame(),
        p - position_tolerance,
        p + position_tolerance,
    )
    ik.AddOrientationConstraint(
        tcp, RotationMatrix(), plant.world_frame(), X_WTcp.rotation(), angle_tolerance
    )
    if min_distance is not None:
        ik.AddMinimumDistanceLowerBoundConstraint(min_distance)
    prog = ik.get_mutable_prog()
    q_full_seed = plant.GetPositions(plant_context).copy()
    arm = panda.arm_joint_indices(plant, model.instance)
    fingers = [
        plant.GetJointByName(n, model.instance).position_start()
        for n in panda.FINGER_JOINTS
    ]
    q_full_seed[arm] = q_seed
    q_full_seed[fingers] = gripper_width / 2
    for f in fingers:
        prog.AddBoundingBoxConstraint(gripper_width / 2, gripper_width / 2, q[f])
    # Hold every non-Panda dof (scene objects) at its default value.
    others = np.setdiff1d(np.arange(plant.num_positions()), np.r_[arm, fingers])
    if len(others):
        prog.AddBoundingBoxConstraint(
            q_full_seed[others], q_full_seed[others], q[others]
        )
    prog.AddQuadraticErrorCost(np.eye(len(arm)), q_seed, q[arm])
    prog.SetInitialGuess(q, q_full_seed)
    result = Solve(prog)
    if not result.is_success():
        raise IkError(
            f"no IK solution for TCP at p_W={np.round(p, 3).tolist()} "
            f"({result.get_solver_id().name()}: {result.get_solution_result()})"
        )
    return result.GetSolution(q)[arm]
