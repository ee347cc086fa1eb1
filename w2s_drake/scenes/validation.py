"""Validation of a scene, generated or brought in: overlaps, robot clearance, reach.

``validate_scene`` reports, without raising:
- objects interpenetrating each other or the table (beyond a tolerance);
- objects overlapping the Panda at its home configuration;
- whether the Panda reaches the payload (TCP at the target's centre, or above the
  container) without touching anything else: from above, horizontally away from the
  robot, or from any direction (not checked in a scene without a target).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.scenes.generator import reach_point
from w2s_drake.scenes.reachability import RobotScene
from w2s_drake.scenes.scene_models import (
    AddScene,
    Interpenetration,
    find_interpenetrations,
)


@dc.dataclass
class ValidationReport:
    """What validate_scene found."""

    interpenetrations: list[Interpenetration]
    robot_overlaps: list[Interpenetration]
    # None: not checked (a planning-only scene without a target).
    reachable: bool | None

    @property
    def ok(self) -> bool:
        """True when nothing is wrong."""
        return (
            not self.interpenetrations
            and not self.robot_overlaps
            and self.reachable is not False
        )

    def problems(self) -> list[str]:
        """One line per problem."""
        lines = [
            f"{a} and {b} interpenetrate by {1000 * d:.1f} mm"
            for a, b, d in self.interpenetrations
        ]
        lines += [
            f"{a} and {b} overlap with the robot at home by {1000 * d:.1f} mm"
            for a, b, d in self.robot_overlaps
        ]
        if self.reachable is False:
            lines.append("the target is unreachable: no collision-free arm pose")
        return lines

    def to_dict(self) -> dict:
        """A JSON-friendly summary."""
        return dict(ok=self.ok, problems=self.problems())


def validate_scene(
    scene: sp.SceneSpec,
    *,
    tolerance: float = 1e-3,
    decomposition: DecompositionConfig | None = None,
    seed: int = 0,
) -> ValidationReport:
    """Checks a scene (see the module docstring).

    Args:
        scene: The scene.
        tolerance: Overlaps up to this depth (m) count as contact.
        decomposition: coacd parameters and cache for Mesh shapes.
        seed: Seed of the random IK starts.
    """
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
    AddScene(scene=scene, plant=plant, decomposition=decomposition)
    plant.Finalize()
    diagram = builder.Build()
    context = plant.GetMyContextFromRoot(diagram.CreateDefaultContext())
    overlaps = find_interpenetrations(plant, context, tolerance=tolerance)
    robot = RobotScene(scene, decomposition=decomposition)
    robot_overlaps = robot.robot_interpenetrations(tolerance=tolerance)
    if scene.task == "grasp" and scene.target is None:  # Nothing to reach.
        return ValidationReport(overlaps, robot_overlaps, None)
    # The approach cones the generator uses (from above; horizontally, away from the
    # robot), then any direction: a narrower cone guides the solver from its starts.
    p_WT = reach_point(scene, decomposition)
    radial = np.array([p_WT[0], p_WT[1], 0.0]) / max(np.linalg.norm(p_WT[:2]), 1e-9)
    cones = [(np.array([0.0, 0.0, -1.0]), np.pi / 2), (radial, np.deg2rad(60))]
    cones.append((radial, np.pi))
    rng = np.random.default_rng(seed)
    touching = scene.target.name if scene.task == "grasp" else None
    # Local search: "unreachable" means no start led to a solution (more starts for
    # the unconstrained cone, where the solver wanders most).
    reachable = any(
        robot.reach(
            p_WT,
            approach_W=a,
            cone=c,
            rng=rng,
            starts=3 if c < np.pi else 8,
            allow_touching=touching,
        ).reachable
        for a, c in cones
    )
    return ValidationReport(overlaps, robot_overlaps, reachable)
