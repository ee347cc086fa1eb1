"""OracleStart: what the scene generator's oracle check chose in a scene (the grasp,
the start, the scripted expert's waypoints) besides its verdict, so a script can run
another policy from the very start the oracle completed the task from
(``w2s_drake.api.oracle_start``)."""

import dataclasses as dc
from typing import Optional

import numpy as np
from pydrake.math import RigidTransform

from w2s_drake.oracles.episode_setup import RolloutConfig
from w2s_drake.oracles.waypoint_oracle import WaypointOracle
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.generator import OracleVerdict


@dc.dataclass
class HeldInHand:
    """A place episode's held object in the closed hand: the fingers' width on
    it, m; its points in its own frame O (N, 3), m; the container's geometry
    (oracles.place_episode.ContainerGeometry)."""

    width: float
    points_O: np.ndarray
    geometry: object


@dc.dataclass
class OracleStart:
    """The oracle check's verdict and, when it completed the task, what with.

    Truthy iff the oracle completed the task. Without a completed run, ``q0`` and
    the rest are None.
    """

    verdict: OracleVerdict
    # The scene the episode runs in: the scene checked (grasp), or it with the held
    # object in the closed hand at q0 (place).
    scene: Optional[sp.SceneSpec] = None
    # The start: 7 arm joint angles, rad.
    q0: Optional[np.ndarray] = None
    # Grasp: the grasp frame G in the world (the TCP there closes on the target).
    X_WG: Optional[RigidTransform] = None
    # Grasp: the annotation's finger opening at the grasp, m.
    width: float = 0.0
    # The oracle's TCP waypoints (WaypointOracle) from q0.
    waypoints: list = dc.field(default_factory=list)
    # Provenance of the target / held object ("category/index/seed" or a mesh key).
    object_source: str = ""
    # Place: the held object in the hand.
    held: Optional[HeldInHand] = None

    def __bool__(self) -> bool:
        return bool(self.verdict)

    def oracle(self, config: RolloutConfig | None = None) -> WaypointOracle:
        """The scripted expert that completed the task from q0 (a SkillPolicy)."""
        if self.q0 is None:
            raise ValueError(
                f"the oracle did not complete the task: {self.verdict.reason}"
            )
        return WaypointOracle(self.waypoints, (config or RolloutConfig()).oracle)
