"""Success and collision, exactly as DESIGN §5 defines them.

- grasp: after the gripper closes the arm lifts 10 cm; success iff the object stays at
  least 5 cm above its start height for the whole 1 s hold, with no robot contact with
  anything but the target (finger contact with the table surface allowed).
- place: after release the object comes to rest inside the container's inner
  footprint, below its rim, with no robot contact with the environment.
- a robot collision anywhere in the episode is a failure, recorded as such.
"""

import dataclasses as dc

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import EventStatus, LeafSystem

FINGERS = ("panda_leftfinger", "panda_rightfinger")


@dc.dataclass
class _Contacts:
    first_collision: str = ""
    first_collision_time: float = -1.0

    def __deepcopy__(self, memo):
        # Drake clones abstract state by deepcopy at every update (100 Hz): both
        # fields are immutable, so a shallow copy is a deep one, without the
        # generic dataclass path (profiled: most of 7 % of a rollout's CPU time,
        # with the executor's state).
        return _Contacts(self.first_collision, self.first_collision_time)


class ContactMonitor(LeafSystem):
    """Watches the plant's contacts and remembers the first forbidden robot contact.

    .. pydrake_system::

        name: ContactMonitor
        input_ports:
        - contact_results

    Allowed: robot-robot (filtered anyway), robot-``allowed`` bodies, and finger-table
    contact when ``fingers_may_touch_table``. The verdict is abstract state, so a new
    context starts clean. With ``terminate`` the update that finds the first
    forbidden contact ends the simulation there (a Simulator's AdvanceTo returns),
    so an episode stops within ``period_s`` of its first collision.
    """

    def __init__(
        self,
        *,
        plant,
        robot_instance,
        allowed_bodies: set,
        table_body,
        fingers_may_touch_table: bool,
        period_s: float = 0.01,
        terminate: bool = False,
    ):
        super().__init__()
        self._terminate = terminate
        self._plant = plant
        robot = set(plant.GetBodyIndices(robot_instance))
        self._robot = robot
        self._allowed = set(allowed_bodies)
        self._table = table_body
        self._fingers = {
            plant.GetBodyByName(n, robot_instance).index() for n in FINGERS
        }
        self._fingers_table = fingers_may_touch_table
        self._contacts_port = self.DeclareAbstractInputPort(
            "contact_results", Value(ContactResults())
        )
        self._verdict = self.DeclareAbstractState(Value(_Contacts()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period_s, 0.0, self._update)

    def _forbidden(self, a, b) -> bool:
        if a not in self._robot:
            a, b = b, a
        if a not in self._robot or b in self._robot or b in self._allowed:
            return False
        return not (self._fingers_table and a in self._fingers and b == self._table)

    def _update(self, context, state) -> EventStatus:
        verdict = context.get_abstract_state(self._verdict).get_value()
        if verdict.first_collision:
            return EventStatus.DidNothing()
        results = self._contacts_port.Eval(context)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            a, b = info.bodyA_index(), info.bodyB_index()
            if self._forbidden(a, b):
                names = sorted(self._plant.get_body(x).name() for x in (a, b))
                state.get_mutable_abstract_state(self._verdict).set_value(
                    _Contacts("/".join(names), context.get_time())
                )
                if self._terminate:
                    return EventStatus.ReachedTermination(self, "a collision")
                break
        return EventStatus.Succeeded()

    def collision(self, context) -> str:
        """'' or 'bodyA/bodyB' of the first forbidden contact."""
        return context.get_abstract_state(self._verdict).get_value().first_collision


# A grasped object must stay this much above its start height over the hold, m.
GRASP_MIN_LIFT = 0.05


def grasp_succeeded(
    z_hold: np.ndarray, z_start: float, *, min_lift: float = GRASP_MIN_LIFT
) -> bool:
    """True iff every object height sampled over the hold is >= z_start + min_lift."""
    return bool(len(z_hold) > 0 and np.all(np.asarray(z_hold) >= z_start + min_lift))


def grasp_failed(
    z_hold: np.ndarray, z_start: float, *, min_lift: float = GRASP_MIN_LIFT
) -> bool:
    """True once a height sampled so far over the hold is below z_start + min_lift:
    grasp_succeeded can then no longer be true, whatever the rest of the hold does,
    so an episode may stop there (its verdict is the same)."""
    return bool(np.any(np.asarray(z_hold) < z_start + min_lift))


@dc.dataclass(frozen=True)
class ContainerGeometry:
    """A container's inner footprint and rim in its frame K (z up)."""

    # Inner footprint: axis-aligned half extents in K's xy, about centre_xy, m.
    inner_half_xy: tuple[float, float]
    # Rim height in K, and floor height in K, m.
    rim_z: float
    floor_z: float
    # The cavity's centre in K's xy, m (not K's origin where a handle sticks out).
    centre_xy: tuple[float, float] = (0.0, 0.0)


def placed_in_container(
    p_KCom: np.ndarray,
    bottom_z_K: float,
    container: ContainerGeometry,
    *,
    speed: float,
    max_speed: float = 0.05,
) -> tuple[bool, str]:
    """(success, reason) for the place task from the object's final state.

    Args:
        p_KCom: the object's centre of mass in the container frame K.
        bottom_z_K: height of the object's lowest point in K.
        container: the container's inner footprint, floor and rim in K.
        speed: the object's speed, m/s ("at rest" is below max_speed).
    """
    hx, hy = container.inner_half_xy
    if speed > max_speed:
        return False, f"object still moving: {speed:.3f} m/s"
    cx, cy = container.centre_xy
    if abs(p_KCom[0] - cx) > hx or abs(p_KCom[1] - cy) > hy:
        return False, "object outside the container's footprint"
    if bottom_z_K > container.rim_z:
        return False, "object resting above the container's rim"
    return True, ""
