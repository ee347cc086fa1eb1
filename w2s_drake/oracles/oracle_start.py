"""OracleStart: what the scene generator's oracle check chose in a scene (the grasp,
the start, the scripted expert's waypoints) besides its verdict, so a script can run
another policy from the very start the oracle completed the task from
(``w2s_drake.api.oracle_start``), or, for place, from any other start with the held
object in the hand as the oracle held it (HeldInHand.scene_at)."""

import dataclasses as dc
from typing import Optional

import numpy as np
from pydrake.math import RigidTransform

from w2s_drake.oracles.episode_setup import RolloutConfig, oracle_diff_ik
from w2s_drake.oracles.place_episode import (
    held_at_configuration,
    place_judge,
    place_oracle_waypoints,
)
from w2s_drake.oracles.waypoint_oracle import WaypointOracle
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.generator import OracleVerdict
from w2s_drake.skills.skill_execution import ExecutionConfig


@dc.dataclass
class HeldInHand:
    """A place episode's held object in the closed hand: the fingers' width on
    it, m; its points in its own frame O (N, 3), m; the container's geometry
    (oracles.place_episode.ContainerGeometry); its pose in the TCP frame E (the
    grasp, kept wherever the hand starts)."""

    width: float
    points_O: np.ndarray
    geometry: object
    X_EO: RigidTransform

    def scene_at(self, scene: sp.SceneSpec, q: np.ndarray) -> sp.SceneSpec:
        """A copy of the place ``scene`` with the held object in the hand of the arm
        at ``q`` (7 joint angles, rad): at X_WE(q) @ X_EO
        (place_episode.held_at_configuration). The scene a place episode from q
        runs in, whatever start q is; the episode closes the fingers to ``width``.
        """
        return held_at_configuration(scene, q, self.X_EO)

    def runner_arguments(self, scene: sp.SceneSpec, q_build: np.ndarray) -> dict:
        """A SkillEpisodeRunner's place arguments for ``scene`` (the held object
        waiting anywhere): the scene with the object in the hand at ``q_build``
        (where the station is built and checked), the fingers closed to ``width``,
        each run's start re-posing it in the hand (held_X_EO), judged as the place
        oracle's episodes are (place_judge, the 0.3 s settle of
        execute_place_episode)."""
        q_build = np.asarray(q_build, float)
        X_WK = scene.container.X_WO.GetDeterministicValue()
        return {
            "scene": self.scene_at(scene, q_build),
            "task": "place",
            "initial_width": self.width,
            "judge": place_judge(X_WK, self.points_O, self.geometry),
            "execution": ExecutionConfig(task="place", settle_s=0.3),
            "q_build": q_build,
            "held_X_EO": self.X_EO,
        }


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

    def oracle(
        self, config: RolloutConfig | None = None, *, q0: np.ndarray | None = None
    ) -> WaypointOracle:
        """The scripted expert that completed the task from q0 (a SkillPolicy).

        With ``q0`` (place only), the expert from that start instead: the place
        oracle keeps the hand's orientation at its start, so its waypoints (above
        the container, down to the release) are recomputed from the TCP's pose at
        q0 (place_episode.place_oracle_waypoints). The grasp oracle's waypoints are
        world poses of the grasp, the same from any start.
        """
        if self.q0 is None:
            raise ValueError(
                f"the oracle did not complete the task: {self.verdict.reason}"
            )
        waypoints = self.waypoints
        if (
            q0 is not None
            and self.held is not None
            and not np.array_equal(np.asarray(q0, dtype=float), self.q0)
        ):
            X_WE0 = oracle_diff_ik().tcp_pose(np.asarray(q0, dtype=float))
            held = self.held
            waypoints = place_oracle_waypoints(
                X_WE0,
                self.scene.container.X_WO.GetDeterministicValue(),
                held.X_EO,
                held.points_O,
                held.geometry,
                held.width,
            )
        return WaypointOracle(waypoints, (config or RolloutConfig()).oracle)
