"""PipelineSupervisor: the stage machine of a deployed episode (reach -> skill).

Before the simulation starts, the pipeline observes the scene and chooses the start
(w2s_drake/pipeline/; the arm is still at its initial configuration and those
stages take wall time, not simulated time). In the simulation the supervisor drives
the station along the planned reach to the chosen start, then hands the station's
command ports to the skill's SkillExecutor, which was initialised to start from the
reach's end at the hand-over time (``SkillExecutor.initialize(..., start_time=)``).
The skill itself is unchanged: it sees the same inputs as in an open scene.
"""

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.trajectories import PiecewisePolynomial, Trajectory

# Stage indices on the ``stage`` output.
STAGES = ("reach", "skill")


def HoldTrajectory(q: np.ndarray) -> Trajectory:
    """A (1 microsecond) reach that stays at q: a start already reached."""
    q = np.asarray(q, float).reshape(7, 1)
    return PiecewisePolynomial.FirstOrderHold([0.0, 1e-6], np.hstack([q, q]))


class PipelineSupervisor(LeafSystem):
    """Moves the station from the reach to the skill.

    .. pydrake_system::

        name: PipelineSupervisor
        input_ports:
        - skill_q_desired
        - skill_v_desired
        - skill_width_desired
        - start_score (optional)
        output_ports:
        - panda_q_desired
        - panda_v_desired
        - gripper_width_desired
        - stage

    The reach is a joint trajectory q(t) (7 rows, rad, from t = 0) kept in the
    context (``set_reach``), so one diagram serves every episode of a scene. Until
    the reach ends the outputs are q(t), dq/dt(t) and the open gripper width (m);
    from then on they pass the skill's commands through. ``stage`` is the index
    into STAGES. ``start_score``, where connected (the AffordanceScorer's score of
    the measured configuration), is read once, at the first 30 Hz tick after the
    hand-over, and kept (``start_score(context)``): the model's score of the start
    the arm actually reached.
    """

    def __init__(self, *, reach_width: float):
        super().__init__()
        self._reach_width = float(reach_width)
        self._reach = self.DeclareAbstractState(Value(HoldTrajectory(np.zeros(7))))
        self._score = self.DeclareDiscreteState([np.nan])
        self._skill_q = self.DeclareVectorInputPort("skill_q_desired", 7)
        self._skill_v = self.DeclareVectorInputPort("skill_v_desired", 7)
        self._skill_width = self.DeclareVectorInputPort("skill_width_desired", 1)
        self.DeclareVectorOutputPort("panda_q_desired", BasicVector(7), self._calc_q)
        self.DeclareVectorOutputPort("panda_v_desired", BasicVector(7), self._calc_v)
        self.DeclareVectorOutputPort(
            "gripper_width_desired", BasicVector(1), self._calc_width
        )
        self.DeclareVectorOutputPort("stage", BasicVector(1), self._calc_stage)
        self._score_port = self.DeclareVectorInputPort("start_score", 1)
        self.DeclarePeriodicDiscreteUpdateEvent(1 / 30, 0.0, self._record_score)

    def _record_score(self, context, state):
        if not self._score_port.HasValue(context):
            return
        if np.isnan(context.get_discrete_state(self._score).value()[0]) and (
            self._reaching(context) is None
        ):
            value = self._score_port.Eval(context)[0]
            state.get_mutable_vector(self._score).SetAtIndex(0, value)

    def start_score(self, context) -> float:
        """The score read at the hand-over (NaN: not yet, or no scorer)."""
        return float(context.get_discrete_state(self._score).value()[0])

    def set_reach(self, context, trajectory: Trajectory) -> float:
        """Sets this episode's reach (in this system's context); returns the
        hand-over time, s (the reach's end)."""
        if trajectory.rows() != 7 or trajectory.cols() != 1:
            raise ValueError(
                f"the reach must be a 7x1 trajectory, got {trajectory.rows()}x"
                f"{trajectory.cols()}"
            )
        if abs(trajectory.start_time()) > 1e-9:
            raise ValueError(
                f"the reach must start at t = 0, not {trajectory.start_time()}"
            )
        context.get_mutable_abstract_state(self._reach).set_value(trajectory.Clone())
        context.get_mutable_discrete_state(self._score).SetAtIndex(0, np.nan)
        return trajectory.end_time()

    def handover_time(self, context) -> float:
        """When the skill takes over, s."""
        return context.get_abstract_state(self._reach).get_value().end_time()

    def stage(self, context) -> str:
        return STAGES[int(self._reaching(context) is None)]

    def _reaching(self, context):
        """The reach trajectory while it runs, else None."""
        reach = context.get_abstract_state(self._reach).get_value()
        return reach if context.get_time() < reach.end_time() else None

    def _calc_q(self, context, output):
        reach = self._reaching(context)
        if reach is None:
            output.SetFromVector(self._skill_q.Eval(context))
        else:
            output.SetFromVector(reach.value(context.get_time()).ravel())

    def _calc_v(self, context, output):
        reach = self._reaching(context)
        if reach is None:
            output.SetFromVector(self._skill_v.Eval(context))
        else:
            output.SetFromVector(reach.EvalDerivative(context.get_time(), 1).ravel())

    def _calc_width(self, context, output):
        if self._reaching(context) is None:
            output.SetFromVector(self._skill_width.Eval(context))
        else:
            output.SetAtIndex(0, self._reach_width)

    def _calc_stage(self, context, output):
        output.SetAtIndex(0, float(self._reaching(context) is None))
