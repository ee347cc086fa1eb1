"""Executing a plan in a diagram: the command source and the executed-motion check.

``AddPlanCommand`` adds a TrajectorySource of the timed plan and splits its output
into the station's ``panda_q_desired`` (7, rad) and ``panda_v_desired`` (7, rad/s)
commands; after simulating, ``check_executed_motion`` checks the logged arm
configurations against the scene's collision checker (same clearance, gaps filled
at the checker's resolution).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import DiagramBuilder, OutputPort
from pydrake.systems.primitives import Demultiplexer, TrajectorySource
from pydrake.trajectories import Trajectory

from w2s_drake.planning.collision_checker import PandaCollisionChecker
from w2s_drake.planning.motion_check import MotionCheck, check_motion


def MakePlanSource(*, trajectory: Trajectory) -> TrajectorySource:
    """A TrajectorySource whose one output is [q; v] (14) of a 7-row q(t).

    Before the start and after the end it holds the end positions with zero
    velocity.
    """
    if trajectory.rows() != 7 or trajectory.cols() != 1:
        raise ValueError(
            f"need a 7x1 arm trajectory, got {trajectory.rows()}x{trajectory.cols()}"
        )
    return TrajectorySource(
        trajectory, output_derivative_order=1, zero_derivatives_beyond_limits=True
    )


def AddPlanCommand(
    *, builder: DiagramBuilder, trajectory: Trajectory, name: str = "plan"
) -> tuple[OutputPort, OutputPort]:
    """Adds the plan's source and a demultiplexer; returns (q_desired, v_desired).

    Connect them to the station's ``panda_q_desired`` and ``panda_v_desired``.
    """
    source = builder.AddNamedSystem(
        f"{name}_source", MakePlanSource(trajectory=trajectory)
    )
    split = builder.AddNamedSystem(f"{name}_demux", Demultiplexer([7, 7]))
    builder.Connect(source.get_output_port(), split.get_input_port())
    return split.get_output_port(0), split.get_output_port(1)


def check_executed_motion(
    *,
    checker: PandaCollisionChecker,
    q_samples: np.ndarray,
    times: np.ndarray | None = None,
) -> MotionCheck:
    """Checks an executed arm motion (e.g. a VectorLogSink of ``panda_state``).

    Args:
        checker: The scene's collision checker (objects at their initial poses).
        q_samples: (N, 7) arm positions in time order, rad, or (N, 14) arm states
            [q, v] (e.g. ``log.data().T`` of a VectorLogSink on ``panda_state``).
        times: (N,) sample times, s.
    Returns:
        MotionCheck: collision_free, the first colliding sample and its time.
    """
    Q = np.asarray(q_samples, dtype=float)
    if Q.ndim != 2 or Q.shape[1] not in (7, 14):
        raise ValueError(f"q_samples: need shape (N, 7) or (N, 14), got {Q.shape}")
    Q = Q[:, :7]
    return check_motion(checker=checker, Q=Q, times=times)
